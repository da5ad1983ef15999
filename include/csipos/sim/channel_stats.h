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
  /// RMS delay spread of the power-delay profile of the rays [s], median, and the standard
  /// deviation of its log10 over positions (38.901's sigma_lgDS).
  double rms_delay_spread_s = 0.0;
  double lg_delay_spread_sigma = 0.0;
  /// Largest excess delay (last ray minus first) [s], median.
  double max_excess_delay_s = 0.0;
  /// Rician K-factor: direct-ray power over the power of all other rays [dB], median, and its
  /// standard deviation over positions [dB].
  double k_factor_db = 0.0;
  double k_factor_sigma_db = 0.0;
  /// Azimuth spread at the AP [deg]: the circular spread of 38.901 Annex A,
  /// sqrt(-2 ln |sum_i P_i e^{j phi_i}| / sum_i P_i), over the rays' arrival azimuths at the
  /// array centre; median and the standard deviation of its log10 over positions.
  double ap_azimuth_spread_deg = 0.0;
  double lg_ap_azimuth_spread_sigma = 0.0;
  /// Wideband path gain mean |H|^2 over trained tones and antenna pairs [dB], min and max.
  double path_gain_min_db = 0.0, path_gain_max_db = 0.0;
  /// Share of ray power arriving later than the cyclic prefix after the first ray, mean.
  double power_beyond_cp = 0.0;
  /// Median |<h(x), h(x + d)>| / (|h(x)| |h(x + d)|) for |d| = 1, 5 and 30 cm in a random
  /// horizontal direction (same heading, same instant).
  double correlation_1cm = 0.0, correlation_5cm = 0.0, correlation_30cm = 0.0;
};

/// A published band of the statistics: log-normal medians and standard deviations.
struct channel_stats_band {
  /// Which table, e.g. "3GPP TR 38.901 InH-Office LoS".
  const char* source = "";
  /// Median RMS delay spread [s] and the standard deviation of its log10.
  double delay_spread_s = 0.0, lg_delay_spread_sigma = 0.0;
  /// K-factor median and standard deviation [dB]; has_k_factor is false where the table
  /// defines none (NLoS).
  bool has_k_factor = false;
  double k_factor_db = 0.0, k_factor_sigma_db = 0.0;
  /// Median azimuth spread at the AP [deg] (38.901's ASD: its tables put the base station on
  /// the departure side; the spread is the same either way) and the deviation of its log10.
  double ap_azimuth_spread_deg = 0.0, lg_ap_azimuth_spread_sigma = 0.0;
};

/// 3GPP TR 38.901 Table 7.5-6 Part 2, InH-Office, LoS or NLoS, at `carrier_hz`.
channel_stats_band inh_office_band(bool los, double carrier_hz);

/// The band a scenario's medians are held to: InH-Office for its clusters.los condition.
channel_stats_band published_band_of(const scenario& s);

/// Measures the statistics of AP `ap_index` at `num_positions` random positions.
channel_stats measure_channel_stats(const scenario& s, std::size_t ap_index,
                                    std::size_t num_positions, std::uint64_t seed);

}  // namespace csipos::sim
