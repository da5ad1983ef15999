// SPDX-License-Identifier: MIT
#include "csipos/sim/frequency_response.h"

#include "csipos/core/check.h"
#include "csipos/core/units.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace csipos::sim {
namespace {

constexpr int lanes = 8;  // tones advanced together; a multiple of the SIMD width

}  // namespace

void synthesize_frequency_response(const ray_set& rays, const ofdm_numerology& numerology,
                                   int num_rx, int num_tx, std::span<cf32> csi) {
  const int w = numerology.num_subcarriers;
  const std::size_t num_pairs = static_cast<std::size_t>(num_rx) * static_cast<std::size_t>(num_tx);
  CSIPOS_CHECK_EQ(csi.size(), static_cast<std::size_t>(w) * num_pairs);
  CSIPOS_CHECK_EQ(rays.num_pairs(), num_pairs);
  std::fill(csi.begin(), csi.end(), cf32(0.0f));
  const auto& used = numerology.used_subcarriers;
  if (used.empty()) return;

  // Tones first..last in blocks of `lanes`; untrained tones in between are computed and dropped.
  const int first = used.front(), last = used.back();
  const int num_blocks = (last - first + lanes) / lanes;
  const std::size_t span_tones = static_cast<std::size_t>(num_blocks) * lanes;
  std::vector<float> acc_re(span_tones), acc_im(span_tones);
  const double f_first = subcarrier_frequency_hz(numerology, first);
  const double k_phase = -two_pi / speed_of_light_m_per_s;

  for (std::size_t pair = 0; pair < num_pairs; ++pair) {
    std::fill(acc_re.begin(), acc_re.end(), 0.0f);
    std::fill(acc_im.begin(), acc_im.end(), 0.0f);
    for (std::size_t r = 0; r < rays.size(); ++r) {
      const double d = rays.length_m(r)[pair];
      const double a = rays.amplitude(r)[pair];
      // Reduce the large start phase (~500 rad) modulo 2 pi in double before going to float.
      const double phase0 = std::remainder(rays.phase_rad(r) + k_phase * f_first * d, two_pi);
      const double step = std::remainder(k_phase * numerology.subcarrier_spacing_hz * d, two_pi);
      const cf64 rot(std::cos(step), std::sin(step));
      float z_re[lanes], z_im[lanes];
      cf64 z = std::polar(a, phase0);
      for (int k = 0; k < lanes; ++k) {
        z_re[k] = static_cast<float>(z.real());
        z_im[k] = static_cast<float>(z.imag());
        z *= rot;
      }
      // The block rotation rot^lanes comes from its own sincos, not from repeated products.
      const double block_step = std::remainder(lanes * step, two_pi);
      const float b_re = static_cast<float>(std::cos(block_step));
      const float b_im = static_cast<float>(std::sin(block_step));
      float* __restrict re = acc_re.data();
      float* __restrict im = acc_im.data();
      for (int block = 0; block < num_blocks; ++block) {
        float* __restrict block_re = re + block * lanes;
        float* __restrict block_im = im + block * lanes;
        for (int k = 0; k < lanes; ++k) {
          block_re[k] += z_re[k];
          block_im[k] += z_im[k];
          const float nr = z_re[k] * b_re - z_im[k] * b_im;
          const float ni = z_re[k] * b_im + z_im[k] * b_re;
          z_re[k] = nr;
          z_im[k] = ni;
        }
      }
    }
    for (int i : used) {
      const std::size_t t = static_cast<std::size_t>(i - first);
      csi[static_cast<std::size_t>(i) * num_pairs + pair] = cf32(acc_re[t], acc_im[t]);
    }
  }
}

}  // namespace csipos::sim
