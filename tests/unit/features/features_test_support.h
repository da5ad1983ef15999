// SPDX-License-Identifier: MIT
// Channels with known structure for the feature tests.
#pragma once

#include "csipos/core/ofdm_numerology.h"
#include "csipos/core/rng.h"
#include "csipos/core/units.h"

#include <cmath>
#include <vector>

namespace csipos::features::testing_support {

/// A numerology with every tone trained (W = w, C = c): the delay transform is then exact.
inline ofdm_numerology all_tones(int w, int c) {
  ofdm_numerology n = vht_numerology(80e6);
  n.num_subcarriers = w;
  n.cp_length = c;
  n.bandwidth_hz = w * n.subcarrier_spacing_hz;  // W tones at 312.5 kHz span W x 312.5 kHz
  n.used_subcarriers.clear();
  for (int i = 0; i < w; ++i) n.used_subcarriers.push_back(i);
  return n;
}

/// CSI [W, MR, MT] of a channel whose taps sit at integer delays `delays` (< C) with random
/// gains per antenna pair: h[s] = sum_d g_d exp(-j 2 pi s d / W) on trained tones.
inline std::vector<cf32> tapped_channel(const ofdm_numerology& n, int mr, int mt,
                                        const std::vector<double>& delays, std::uint64_t seed) {
  rng r(seed);
  const int w = n.num_subcarriers;
  std::vector<cf32> h(static_cast<std::size_t>(w * mr * mt));
  std::vector<cf64> gains(delays.size() * mr * mt);
  for (auto& g : gains) g = r.complex_normal();
  for (int i : n.used_subcarriers) {
    const double s = subcarrier_number(i, w);
    for (int p = 0; p < mr * mt; ++p) {
      cf64 v = 0.0;
      for (std::size_t d = 0; d < delays.size(); ++d) {
        v += gains[d * mr * mt + p] * std::polar(1.0, -two_pi * s * delays[d] / w);
      }
      h[static_cast<std::size_t>(i * mr * mt + p)] = cf32(v);
    }
  }
  return h;
}

/// Multiplies CSI [W, pairs] by exp(-j 2 pi s delay / W).
inline void delay_by(std::vector<cf32>& h, int w, int pairs, double delay) {
  for (int i = 0; i < w; ++i) {
    const cf32 rot(std::polar(1.0, -two_pi * subcarrier_number(i, w) * delay / w));
    for (int p = 0; p < pairs; ++p) h[static_cast<std::size_t>(i * pairs + p)] *= rot;
  }
}

inline double cosine(const std::vector<float>& a, const std::vector<float>& b) {
  double ab = 0, aa = 0, bb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ab += double(a[i]) * b[i];
    aa += double(a[i]) * a[i];
    bb += double(b[i]) * b[i];
  }
  return ab / std::sqrt(aa * bb);
}

}  // namespace csipos::features::testing_support
