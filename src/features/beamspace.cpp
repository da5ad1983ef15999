// SPDX-License-Identifier: MIT
#include "csipos/features/beamspace.h"

#include "csipos/core/check.h"
#include "csipos/core/units.h"

#include <cmath>
#include <vector>

namespace csipos::features {

void beamspace_magnitude(std::span<const cf32> taps, int num_rx, int num_taps,
                         std::span<float> out) {
  const std::size_t mr = static_cast<std::size_t>(num_rx), c = static_cast<std::size_t>(num_taps);
  CSIPOS_CHECK_EQ(taps.size(), mr * c);
  CSIPOS_CHECK_EQ(out.size(), mr * c);
  // Unitary DFT over antennas: F[u, n] = exp(-j 2 pi u n / MR) / sqrt(MR). MR is small (<= 16),
  // so the direct product beats an FFT call.
  std::vector<cf32> f(mr * mr);
  const double scale = 1.0 / std::sqrt(static_cast<double>(mr));
  for (std::size_t u = 0; u < mr; ++u) {
    for (std::size_t n = 0; n < mr; ++n) {
      f[u * mr + n] = cf32(std::polar(scale, -two_pi * static_cast<double>((u * n) % mr) / static_cast<double>(mr)));
    }
  }
  for (std::size_t u = 0; u < mr; ++u) {
    for (std::size_t k = 0; k < c; ++k) {
      cf32 y(0.0f);
      for (std::size_t n = 0; n < mr; ++n) y += f[u * mr + n] * taps[n * c + k];
      // sqrt of the squares: std::abs calls hypotf, whose overflow care costs 5x here.
      out[u * c + k] = std::sqrt(y.real() * y.real() + y.imag() * y.imag());
    }
  }
}

}  // namespace csipos::features
