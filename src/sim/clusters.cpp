// SPDX-License-Identifier: MIT
#include "csipos/sim/clusters.h"

#include "csipos/core/error.h"
#include "csipos/core/rng.h"
#include "csipos/core/units.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <numeric>
#include <span>
#include <utility>

namespace csipos::sim {
namespace {

constexpr double deg = std::numbers::pi / 180.0;
// 38.901 drops clusters more than 25 dB below the strongest (step 6).
constexpr double weakest_cluster_db = -25.0;
// A scatterer pair needs some excess path to sit anywhere but on the direct line: clusters at
// zero excess delay (the first one in LoS) get this much [m], i.e. 1 ns.
constexpr double min_excess_path_m = 0.3;
// Scatterers keep this distance from the antennas [m] and stay this far inside the walls.
constexpr double min_bounce_distance_m = 0.2;
constexpr double wall_margin_m = 0.05;

// Ray offset angles for a unit RMS angle spread, 38.901 Table 7.5-3.
constexpr std::array<double, 20> ray_offsets = {
    0.0447, -0.0447, 0.1413, -0.1413, 0.2492, -0.2492, 0.3715, -0.3715, 0.5129, -0.5129,
    0.6797, -0.6797, 0.8844, -0.8844, 1.1481, -1.1481, 1.5195, -1.5195, 2.1551, -2.1551};

// Linear interpolation in a (N, value) table, clamped at the ends.
double interpolate(std::span<const std::pair<double, double>> table, double n) {
  if (n <= table.front().first) return table.front().second;
  for (std::size_t i = 1; i < table.size(); ++i) {
    if (n <= table[i].first) {
      const auto [n0, v0] = table[i - 1];
      const auto [n1, v1] = table[i];
      return v0 + (v1 - v0) * (n - n0) / (n1 - n0);
    }
  }
  return table.back().second;
}

// Scaling factors of the azimuth (7.5-10) and zenith (7.5-15) spreads for N clusters.
double azimuth_scaling(int n, bool los, double k_db) {
  static constexpr std::array<std::pair<double, double>, 12> nlos = {{{4, 0.779}, {5, 0.860}, {8, 1.018},
      {10, 1.090}, {11, 1.123}, {12, 1.146}, {14, 1.190}, {15, 1.211}, {16, 1.226}, {19, 1.273},
      {20, 1.289}, {25, 1.358}}};
  const double c = interpolate(nlos, n);
  return los ? c * (1.1035 - 0.028 * k_db - 0.002 * k_db * k_db + 0.0001 * k_db * k_db * k_db) : c;
}
double zenith_scaling(int n, bool los, double k_db) {
  static constexpr std::array<std::pair<double, double>, 8> nlos = {{{8, 0.889}, {10, 0.957}, {11, 1.031},
      {12, 1.104}, {15, 1.1088}, {19, 1.184}, {20, 1.178}, {25, 1.282}}};
  const double c = interpolate(nlos, n);
  return los ? c * (1.3086 + 0.0339 * k_db - 0.0077 * k_db * k_db + 0.0002 * k_db * k_db * k_db) : c;
}

vec3 direction(double azimuth_rad, double zenith_rad) {
  return {std::sin(zenith_rad) * std::cos(azimuth_rad), std::sin(zenith_rad) * std::sin(azimuth_rad),
          std::cos(zenith_rad)};
}

// Distance from p (inside the box) along unit vector u to the box's boundary.
double distance_to_wall(const room& r, const vec3& p, const vec3& u) {
  double t = 1e9;
  for (int a = 0; a < 3; ++a) {
    if (u[a] > 1e-12) t = std::min(t, (r.size_m[a] - p[a]) / u[a]);
    if (u[a] < -1e-12) t = std::min(t, -p[a] / u[a]);
  }
  return t;
}

// Cluster angles at one end (38.901 (7.5-9)-(7.5-16)): spread `spread_rad` around the LoS
// direction, scaled by `scaling`, `log_power` = ln(P_n / max P). Azimuths use the square-root
// law, zeniths the linear one.
std::vector<double> cluster_angles(std::span<const double> log_power, double spread_rad,
                                   double scaling, bool zenith, bool los, double los_angle_rad,
                                   rng& engine) {
  const std::size_t n = log_power.size();
  std::vector<double> out(n);
  // Azimuth: the 1.4 converts the spread of a wrapped Gaussian to that of the Laplacian-like
  // cluster angles (7.5-9).
  for (std::size_t i = 0; i < n; ++i) {
    const double base = zenith ? -spread_rad * log_power[i] / scaling
                               : 2.0 * (spread_rad / 1.4) * std::sqrt(-log_power[i]) / scaling;
    const double sign = engine.uniform() < 0.5 ? -1.0 : 1.0;
    const double jitter = engine.normal() * spread_rad / 7.0;
    out[i] = sign * base + jitter;
  }
  // In LoS the first (strongest) cluster is forced onto the LoS direction (7.5-12, 7.5-16).
  const double shift = los ? out[0] : 0.0;
  for (auto& a : out) a = a - shift + los_angle_rad;
  return out;
}

void check_range(double v, double lo, double hi, const char* prefix, const char* field) {
  if (!(v >= lo && v <= hi)) raise("{}.{} = {}; must be in [{}, {}]", prefix, field, v, lo, hi);
}

}  // namespace

void validate(const cluster_config& c, const char* p) {
  if (c.num_clusters < 1 || c.num_clusters > 25) raise("{}.num_clusters = {}; must be in [1, 25]", p, c.num_clusters);
  if (c.rays_per_cluster < 1 || c.rays_per_cluster > 20) {
    raise("{}.rays_per_cluster = {}; must be in [1, 20]", p, c.rays_per_cluster);
  }
  check_range(c.delay_spread_s, 1e-10, 1e-6, p, "delay_spread_s");
  check_range(c.delay_scaling, 1.0, 10.0, p, "delay_scaling");
  check_range(c.k_factor_db, -20.0, 30.0, p, "k_factor_db");
  check_range(c.cluster_shadowing_db, 0.0, 20.0, p, "cluster_shadowing_db");
  check_range(c.ap_azimuth_spread_deg, 0.1, 180.0, p, "ap_azimuth_spread_deg");
  check_range(c.ap_zenith_spread_deg, 0.1, 90.0, p, "ap_zenith_spread_deg");
  check_range(c.ue_azimuth_spread_deg, 0.1, 180.0, p, "ue_azimuth_spread_deg");
  check_range(c.ue_zenith_spread_deg, 0.1, 90.0, p, "ue_zenith_spread_deg");
  check_range(c.cluster_ap_azimuth_spread_deg, 0.0, 90.0, p, "cluster_ap_azimuth_spread_deg");
  check_range(c.cluster_ap_zenith_spread_deg, 0.0, 90.0, p, "cluster_ap_zenith_spread_deg");
  check_range(c.cluster_ue_azimuth_spread_deg, 0.0, 90.0, p, "cluster_ue_azimuth_spread_deg");
  check_range(c.cluster_ue_zenith_spread_deg, 0.0, 90.0, p, "cluster_ue_zenith_spread_deg");
  check_range(c.power_db, -60.0, 20.0, p, "power_db");
}

cluster_config inh_office_clusters(bool los, double carrier_hz) {
  // 3GPP TR 38.901 V16 Table 7.5-6 Part 2, InH-Office; fc in GHz; lg = log10; medians.
  const double lf = std::log10(1.0 + carrier_hz / 1e9);
  cluster_config c;
  c.enabled = true;
  c.los = los;
  if (los) {
    c.num_clusters = 15;
    c.delay_spread_s = std::pow(10.0, -0.01 * lf - 7.692);
    c.delay_scaling = 3.6;
    c.k_factor_db = 7.0;
    c.cluster_shadowing_db = 6.0;
    c.ap_azimuth_spread_deg = std::pow(10.0, 1.60);
    c.ap_zenith_spread_deg = std::pow(10.0, -1.43 * lf + 2.228);
    c.ue_azimuth_spread_deg = std::pow(10.0, -0.19 * lf + 1.781);
    c.ue_zenith_spread_deg = std::pow(10.0, -0.26 * lf + 1.44);
    c.cluster_ue_azimuth_spread_deg = 8.0;
    c.power_db = -c.k_factor_db;
  } else {
    c.num_clusters = 19;
    c.delay_spread_s = std::pow(10.0, -0.28 * lf - 7.173);
    c.delay_scaling = 3.0;
    c.k_factor_db = 0.0;
    c.cluster_shadowing_db = 3.0;
    c.ap_azimuth_spread_deg = std::pow(10.0, 1.62);
    c.ap_zenith_spread_deg = std::pow(10.0, 1.08);
    c.ue_azimuth_spread_deg = std::pow(10.0, -0.11 * lf + 1.863);
    c.ue_zenith_spread_deg = std::pow(10.0, -0.15 * lf + 1.387);
    c.cluster_ue_azimuth_spread_deg = 11.0;
    c.power_db = 0.0;
  }
  c.rays_per_cluster = 20;
  c.cluster_ap_azimuth_spread_deg = 5.0;
  c.cluster_ap_zenith_spread_deg = 3.0 / 8.0 * c.ap_zenith_spread_deg;
  c.cluster_ue_zenith_spread_deg = 9.0;
  return c;
}

std::vector<cluster_ray> draw_cluster_rays(const cluster_config& c, const room& r, const vec3& ap_m,
                                           const vec3& ue_reference_m, double wavelength_m,
                                           std::uint64_t seed) {
  validate(c, "cluster_config");
  rng engine(seed);
  const auto n = static_cast<std::size_t>(c.num_clusters);
  const double k_db = c.los ? c.k_factor_db : 0.0;
  const double k_lin = db_to_power(k_db);

  // Step 5: delays, exponential with mean r_tau DS, sorted from 0; in LoS divided by C_tau so
  // that the spread with the LoS spike matches DS (7.5-3).
  std::vector<double> delay_s(n);
  for (auto& d : delay_s) d = -c.delay_scaling * c.delay_spread_s * std::log(1.0 - engine.uniform());
  const double first = *std::min_element(delay_s.begin(), delay_s.end());
  for (auto& d : delay_s) d -= first;
  std::sort(delay_s.begin(), delay_s.end());
  // Step 6: powers, exponential profile with per-cluster shadowing (7.5-5).
  std::vector<double> power(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double shadow_db = engine.normal() * c.cluster_shadowing_db;
    power[i] = std::exp(-delay_s[i] * (c.delay_scaling - 1.0) / (c.delay_scaling * c.delay_spread_s)) *
               std::pow(10.0, -shadow_db / 10.0);
  }
  // (7.5-3)'s C_tau is kept for fidelity to the procedure; the exact-DS scaling below
  // supersedes it (it is scale-invariant).
  if (c.los) {
    const double c_tau = 0.7705 - 0.0433 * k_db + 0.0002 * k_db * k_db + 0.000017 * k_db * k_db * k_db;
    for (auto& d : delay_s) d /= c_tau;
  }
  const double total = std::accumulate(power.begin(), power.end(), 0.0);
  for (auto& p : power) p /= total;
  // The angles see the powers with the LoS spike on the first cluster (7.5-8).
  std::vector<double> log_power(n);
  {
    std::vector<double> with_los(power);
    if (c.los) {
      for (auto& p : with_los) p /= (k_lin + 1.0);
      with_los[0] += k_lin / (k_lin + 1.0);
    }
    const double strongest = *std::max_element(with_los.begin(), with_los.end());
    for (std::size_t i = 0; i < n; ++i) log_power[i] = std::log(with_los[i] / strongest);
  }

  // One draw of N clusters realises a delay spread that scatters around DS (N = 15 exponential
  // delays); scale the delays so that this draw -- the room's only one -- has exactly the
  // model's DS at the reference position, the LoS spike included in LoS (as 38.901 defines DS).
  {
    const double spike = c.los ? k_lin / (k_lin + 1.0) : 0.0;
    double mean = 0.0, second = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double w = (1.0 - spike) * power[i];
      mean += w * delay_s[i];
      second += w * delay_s[i] * delay_s[i];
    }
    const double realised = std::sqrt(std::max(second - mean * mean, 0.0));
    if (realised > 0.0) {
      for (auto& d : delay_s) d *= c.delay_spread_s / realised;
    }
  }

  // Step 7: angles around the LoS directions, at the AP (towards the UE) and at the UE.
  const vec3 to_ue = ue_reference_m - ap_m;
  const double d0 = norm(to_ue);
  const double ap_los_az = std::atan2(to_ue.y, to_ue.x), ap_los_zen = std::acos(to_ue.z / d0);
  const double ue_los_az = std::atan2(-to_ue.y, -to_ue.x), ue_los_zen = std::acos(-to_ue.z / d0);
  const double c_phi = azimuth_scaling(c.num_clusters, c.los, k_db);
  const double c_theta = zenith_scaling(c.num_clusters, c.los, k_db);
  const auto ap_az = cluster_angles(log_power, c.ap_azimuth_spread_deg * deg, c_phi, false, c.los, ap_los_az, engine);
  const auto ap_zen = cluster_angles(log_power, c.ap_zenith_spread_deg * deg, c_theta, true, c.los, ap_los_zen, engine);
  const auto ue_az = cluster_angles(log_power, c.ue_azimuth_spread_deg * deg, c_phi, false, c.los, ue_los_az, engine);
  const auto ue_zen = cluster_angles(log_power, c.ue_zenith_spread_deg * deg, c_theta, true, c.los, ue_los_zen, engine);

  // Clusters far below the strongest are dropped; the kept ones carry the component's power.
  const double strongest = *std::max_element(power.begin(), power.end());
  std::vector<bool> keep(n);
  double kept = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    keep[i] = power_to_db(power[i] / strongest) >= weakest_cluster_db;
    if (keep[i]) kept += power[i];
  }
  const double los_amplitude = wavelength_m / (4.0 * std::numbers::pi * d0);
  const double scale = los_amplitude * std::sqrt(db_to_power(c.power_db));
  const auto m_rays = static_cast<std::size_t>(c.rays_per_cluster);
  std::vector<cluster_ray> out;
  for (std::size_t i = 0; i < n; ++i) {
    if (!keep[i]) continue;
    // Step 8: the AP-side and UE-side ray offsets are paired at random.
    std::array<std::size_t, 20> perm_ue{}, perm_zen_ap{}, perm_zen_ue{};
    for (auto* perm : {&perm_ue, &perm_zen_ap, &perm_zen_ue}) {
      std::iota(perm->begin(), perm->begin() + static_cast<std::ptrdiff_t>(m_rays), std::size_t{0});
      for (std::size_t k = m_rays; k > 1; --k) std::swap((*perm)[k - 1], (*perm)[engine.uniform_index(k)]);
    }
    const double length_m = d0 + std::max(delay_s[i] * speed_of_light_m_per_s, min_excess_path_m);
    for (std::size_t m = 0; m < m_rays; ++m) {
      const vec3 u_ap = direction(ap_az[i] + c.cluster_ap_azimuth_spread_deg * deg * ray_offsets[m],
                                  std::clamp(ap_zen[i] + c.cluster_ap_zenith_spread_deg * deg *
                                                             ray_offsets[perm_zen_ap[m]], 0.01, std::numbers::pi - 0.01));
      const vec3 u_ue = direction(ue_az[i] + c.cluster_ue_azimuth_spread_deg * deg * ray_offsets[perm_ue[m]],
                                  std::clamp(ue_zen[i] + c.cluster_ue_zenith_spread_deg * deg *
                                                             ray_offsets[perm_zen_ue[m]], 0.01, std::numbers::pi - 0.01));
      // Bounce points somewhere along the two directions inside the room; pulled in towards
      // the antennas until the path closes with the cluster's length (triangle inequality).
      // An antenna close to a surface (an AP under the ceiling) may have less room than
      // min_bounce_distance_m in this direction: then the bounce lies in what there is.
      auto reach = [&r](const vec3& from, const vec3& u) {
        const double wall = distance_to_wall(r, from, u);
        return wall - wall_margin_m >= min_bounce_distance_m ? wall - wall_margin_m : 0.5 * wall;
      };
      const double reach_ap = reach(ap_m, u_ap), reach_ue = reach(ue_reference_m, u_ue);
      double r_ap = engine.uniform(std::min(min_bounce_distance_m, reach_ap), reach_ap);
      double r_ue = engine.uniform(std::min(min_bounce_distance_m, reach_ue), reach_ue);
      cluster_ray ray;
      for (int shrink = 0; shrink < 60; ++shrink) {
        ray.last_bounce_m = ap_m + u_ap * r_ap;
        ray.first_bounce_m = ue_reference_m + u_ue * r_ue;
        const double gap = distance(ray.first_bounce_m, ray.last_bounce_m);
        ray.middle_length_m = length_m - r_ap - r_ue;
        if (ray.middle_length_m >= gap) break;
        r_ap *= 0.8;
        r_ue *= 0.8;
      }
      ray.middle_length_m = std::max(ray.middle_length_m, distance(ray.first_bounce_m, ray.last_bounce_m));
      ray.reference_length_m = unfolded_length_m(ray, ue_reference_m, ap_m);
      ray.reference_amplitude = scale * std::sqrt(power[i] / kept / static_cast<double>(m_rays));
      ray.phase_rad = engine.uniform(0.0, two_pi);
      ray.cluster_index = static_cast<int>(i);
      out.push_back(ray);
    }
  }
  return out;
}

}  // namespace csipos::sim
