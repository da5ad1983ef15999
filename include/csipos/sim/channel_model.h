// SPDX-License-Identifier: MIT
// The physical channel of a scenario: from a robot pose and a time to the rays at each AP
// (geometry -> paths), and from rays to clean or impaired CSI (paths -> frequency response ->
// impairments -> noise). One object per campaign; const methods are thread-safe.
#pragma once

#include "csipos/core/complex.h"
#include "csipos/sim/clusters.h"
#include "csipos/sim/image_source.h"
#include "csipos/sim/ray.h"
#include "csipos/sim/scenario.h"

#include <cstdint>
#include <span>
#include <vector>

namespace csipos::sim {

/// Antenna element positions [m] of AP `ap_index` [num_rx].
std::vector<vec3> ap_antenna_positions(const scenario& s, std::size_t ap_index);
/// Antenna element positions [m] of the UE at `p` [num_tx]: a line across the heading.
std::vector<vec3> ue_antenna_positions(const scenario& s, const pose& p);

class channel_model {
 public:
  /// `seed` and `campaign` select the people's walks and the receive-chain phases; the same
  /// (scenario, seed, campaign) always gives the same channel. `duration_s` bounds the times
  /// that will be asked for (people walk for that long).
  channel_model(scenario s, std::uint64_t seed, int campaign, double duration_s);

  const scenario& config() const { return scenario_; }
  const ofdm_numerology& numerology() const { return numerology_; }

  /// People at time t, as blockers (their scattering is added by rays()).
  std::vector<cylinder_blocker> people_at(double time_s) const;

  /// Rays from the UE at `p` to AP `ap_index` ([num_rx, num_tx] pairs), into `out`.
  void rays(std::size_t ap_index, const pose& p, ray_set& out) const;

  /// Clean CSI [num_subcarriers, num_rx, num_tx] of AP `ap_index` for the UE at `p`.
  void clean_csi(std::size_t ap_index, const pose& p, std::span<cf32> csi,
                 ray_set& scratch) const;

  /// CSI as the AP measures it for packet `sample_index` of the campaign: clean CSI with the
  /// campaign's receive-chain phases and the packet's own impairments and noise (drawn from
  /// a stream derived from sample_index, so independent of thread count and order).
  void measured_csi(std::size_t ap_index, const pose& p, std::uint64_t sample_index,
                    std::span<cf32> csi, ray_set& scratch) const;

 private:
  scenario scenario_;
  ofdm_numerology numerology_;
  double wavelength_m_;
  std::uint64_t campaign_seed_;
  std::vector<image_index> images_;
  std::vector<std::vector<vec3>> ap_antennas_;     // per AP [num_rx]
  std::vector<std::vector<double>> rx_phases_;     // per AP [num_rx]
  std::vector<std::vector<cluster_ray>> cluster_rays_;  // per AP, empty when clusters are off
  double people_step_s_ = 0.1;
  std::vector<std::vector<pose>> people_walks_;    // per person, one pose per people_step_s_
};

}  // namespace csipos::sim
