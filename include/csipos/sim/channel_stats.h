// SPDX-License-Identifier: MIT
// Sanity statistics of a scenario's clean channel (no impairments), for docs/simulator.md and
// `csipos sim-stats`: is the simulated room physically plausible?
#pragma once

#include "csipos/sim/scenario.h"

#include <cstdint>

namespace csipos::sim {

/// Medians (and ranges) over random UE positions in the scenario's area.
struct channel_stats {
  std::size_t num_positions = 0;
  /// RMS delay spread of the power-delay profile of the rays [s], median.
  double rms_delay_spread_s = 0.0;
  /// Largest excess delay (last ray minus first) [s], median.
  double max_excess_delay_s = 0.0;
  /// Rician K-factor: direct-ray power over the power of all other rays [dB], median.
  double k_factor_db = 0.0;
  /// Wideband path gain mean |H|^2 over trained tones and antenna pairs [dB], min and max.
  double path_gain_min_db = 0.0, path_gain_max_db = 0.0;
  /// Share of ray power arriving later than the cyclic prefix after the first ray, mean.
  double power_beyond_cp = 0.0;
  /// Median |<h(x), h(x + d)>| / (|h(x)| |h(x + d)|) for |d| = 1, 5 and 30 cm in a random
  /// horizontal direction (same heading, same instant).
  double correlation_1cm = 0.0, correlation_5cm = 0.0, correlation_30cm = 0.0;
};

/// Measures the statistics of AP `ap_index` at `num_positions` random positions.
channel_stats measure_channel_stats(const scenario& s, std::size_t ap_index,
                                    std::size_t num_positions, std::uint64_t seed);

}  // namespace csipos::sim
