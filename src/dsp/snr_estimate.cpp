// SPDX-License-Identifier: MIT
#include "csipos/dsp/snr_estimate.h"

#include "csipos/core/check.h"
#include "csipos/core/units.h"

#include <cmath>
#include <limits>
#include <vector>

namespace csipos::dsp {

double snr_estimate::snr_db() const {
  if (noise_variance <= 0.0) return std::numeric_limits<double>::infinity();
  return power_to_db(signal_power / noise_variance);
}

snr_estimate estimate_snr(std::span<const cf32> csi, const ofdm_numerology& numerology,
                          int num_pairs) {
  const std::size_t pairs = static_cast<std::size_t>(num_pairs);
  CSIPOS_CHECK_EQ(csi.size(), static_cast<std::size_t>(numerology.num_subcarriers) * pairs);
  const auto& used = numerology.used_subcarriers;
  std::vector<bool> trained(static_cast<std::size_t>(numerology.num_subcarriers), false);
  for (int i : used) trained[i] = true;

  double total_power = 0.0, difference_power = 0.0;
  std::size_t num_values = 0, num_differences = 0;
  for (std::size_t p = 0; p < pairs; ++p) {
    auto h = [&](int i) { return cf64(csi[static_cast<std::size_t>(i) * pairs + p]); };
    // Common phase slope from adjacent-tone products; derotating by it removes the timing
    // offset, which would otherwise dominate the second difference.
    cf64 slope_sum = 0.0;
    for (int i : used) {
      if (i + 1 < numerology.num_subcarriers && trained[i + 1]) slope_sum += h(i + 1) * std::conj(h(i));
      total_power += std::norm(h(i));
      ++num_values;
    }
    // One rotation per antenna pair, not two sincos per tone.
    const cf64 forward = std::polar(1.0, std::arg(slope_sum)), backward = std::conj(forward);
    for (int i : used) {
      if (i < 1 || i + 1 >= numerology.num_subcarriers || !trained[i - 1] || !trained[i + 1]) continue;
      const cf64 prev = h(i - 1) * forward;
      const cf64 next = h(i + 1) * backward;
      difference_power += std::norm(prev - 2.0 * h(i) + next);
      ++num_differences;
    }
  }
  snr_estimate e;
  if (num_differences == 0 || num_values == 0) return e;
  e.noise_variance = difference_power / static_cast<double>(num_differences) / 6.0;
  e.signal_power = std::max(total_power / static_cast<double>(num_values) - e.noise_variance, 0.0);
  return e;
}

}  // namespace csipos::dsp
