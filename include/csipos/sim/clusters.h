// SPDX-License-Identifier: MIT
// A spatially consistent cluster component: the dense, diffuse multipath of a real room that a
// box with specular walls lacks. Clusters follow the stochastic procedure of 3GPP TR 38.901
// §7.5 (steps 5-7: delays, powers, angles at both ends, intra-cluster rays) for the scenario's
// large-scale parameters, but every ray is then *placed* in the room, as QuaDRiGa does: a
// first-bounce scatterer near the UE side and a last-bounce scatterer near the AP side,
// joined by a fixed virtual length. Drawn once per room layout (seeded by the layout, not the
// campaign), they make the channel a deterministic, smooth function of the UE position and
// heading -- the property that lets fingerprints interpolate -- while at the reference position
// the delays, powers and angles are exactly the drawn ones.
#pragma once

#include "csipos/core/vec3.h"
#include "csipos/sim/room.h"

#include <cstdint>
#include <vector>

namespace csipos::sim {

/// Large-scale parameters of the cluster component (medians of 38.901 Table 7.5-6 for the
/// presets; see inh_office_clusters). Angles in degrees here because the tables give them so.
struct cluster_config {
  /// Whether the component is on.
  bool enabled = false;
  /// 38.901 LoS formulas (delay and angle scaling with the K-factor) or NLoS ones.
  bool los = true;
  /// Clusters N, in [1, 25], and rays per cluster M, in [1, 20].
  int num_clusters = 15;
  int rays_per_cluster = 20;
  /// RMS delay spread DS of the model [s], > 0, and the delay scaling r_tau, >= 1.
  double delay_spread_s = 20e-9;
  double delay_scaling = 3.6;
  /// Rician K-factor of the model [dB] (LoS only: scales delays and angles, 38.901 (7.5-3),
  /// (7.5-10)).
  double k_factor_db = 7.0;
  /// Per-cluster shadowing standard deviation [dB], >= 0.
  double cluster_shadowing_db = 6.0;
  /// Azimuth / zenith spread at the AP [deg] (38.901's ASD / ZSD: its tables put the base
  /// station on the departure side) and at the UE (ASA / ZSA), each > 0.
  double ap_azimuth_spread_deg = 40.0;
  double ap_zenith_spread_deg = 12.4;
  double ue_azimuth_spread_deg = 42.7;
  double ue_zenith_spread_deg = 17.1;
  /// Intra-cluster spreads [deg], >= 0: c_ASD, c_ZSD (3/8 of the median ZSD), c_ASA, c_ZSA.
  double cluster_ap_azimuth_spread_deg = 5.0;
  double cluster_ap_zenith_spread_deg = 4.6;
  double cluster_ue_azimuth_spread_deg = 8.0;
  double cluster_ue_zenith_spread_deg = 9.0;
  /// Total power of the component at the reference position relative to the free-space
  /// direct path there [dB]. 38.901 gives the clusters 1/K of the LoS power (-K dB) in LoS and,
  /// at room distances, the LoS path loss in NLoS (0 dB: its NLoS path loss falls below the LoS
  /// one under ~5 m and is clamped to it).
  double power_db = -7.0;
  /// Seed of the layout: same seed, same clusters, whatever the campaign seed.
  int layout_seed = 1;
};

/// One ray of the cluster component, fixed in the room: UE -> first bounce -> (virtual path of
/// middle_length_m) -> last bounce -> AP. A single-bounce ray has first == last, middle 0.
struct cluster_ray {
  vec3 first_bounce_m;
  vec3 last_bounce_m;
  double middle_length_m = 0.0;
  /// Amplitude at the reference position and the unfolded length there [m]; elsewhere the
  /// amplitude scales as reference_length_m / length (spherical spreading over the path).
  double reference_amplitude = 0.0;
  double reference_length_m = 0.0;
  /// Phase of the interactions [rad], fixed.
  double phase_rad = 0.0;
  /// Cluster the ray belongs to, in [0, num_clusters).
  int cluster_index = 0;
};

/// Checks ranges; throws csipos::error naming the field of `field_prefix` (e.g.
/// "scenario.clusters").
void validate(const cluster_config& c, const char* field_prefix);

/// The published InH-Office large-scale parameters (3GPP TR 38.901 Table 7.5-6 Part 2, medians)
/// at `carrier_hz`, LoS or NLoS, as a ready (enabled) cluster_config.
cluster_config inh_office_clusters(bool los, double carrier_hz);

/// Draws the rays of one AP's cluster component for the room `r`, the AP at `ap_m` and the
/// reference UE position `ue_reference_m` (the centre of the area at antenna height). Delays,
/// powers and angles follow 38.901 §7.5 steps 5-7 at the reference position; scatterers lie
/// inside the room. Amplitudes are relative to the free-space direct path (wavelength
/// `wavelength_m`). Deterministic in (config, seed).
std::vector<cluster_ray> draw_cluster_rays(const cluster_config& c, const room& r, const vec3& ap_m,
                                           const vec3& ue_reference_m, double wavelength_m,
                                           std::uint64_t seed);

/// Unfolded length [m] of ray `ray` from a UE antenna at `ue_m` to an AP antenna at `ap_m`.
inline double unfolded_length_m(const cluster_ray& ray, const vec3& ue_m, const vec3& ap_m) {
  return distance(ue_m, ray.first_bounce_m) + ray.middle_length_m + distance(ray.last_bounce_m, ap_m);
}

}  // namespace csipos::sim
