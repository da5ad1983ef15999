// SPDX-License-Identifier: MIT
#include "csipos/sim/channel_stats.h"

#include "csipos/core/check.h"
#include "csipos/core/rng.h"
#include "csipos/core/units.h"
#include "csipos/sim/channel_model.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace csipos::sim {
namespace {

double median(std::vector<double> v) {
  CSIPOS_CHECK(!v.empty());
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double correlation(std::span<const cf32> a, std::span<const cf32> b) {
  cf64 inner = 0.0;
  double na = 0.0, nb = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    inner += cf64(std::conj(a[i])) * cf64(b[i]);
    na += std::norm(a[i]);
    nb += std::norm(b[i]);
  }
  return std::abs(inner) / std::sqrt(na * nb);
}

double sigma(const std::vector<double>& v) {
  double mean = 0.0, second = 0.0;
  for (double x : v) mean += x / static_cast<double>(v.size());
  for (double x : v) second += (x - mean) * (x - mean) / static_cast<double>(v.size());
  return std::sqrt(second);
}

// Standard deviation of log10(v).
double lg_sigma(std::vector<double> v) {
  for (auto& x : v) x = std::log10(x);
  return sigma(v);
}

}  // namespace

channel_stats_band inh_office_band(bool los, double carrier_hz) {
  // The medians are the cluster component's parameters (one table, in inh_office_clusters);
  // the spreads of Table 7.5-6 Part 2 over positions are added here.
  const auto c = inh_office_clusters(los, carrier_hz);
  const double lf = std::log10(1.0 + carrier_hz / 1e9);
  channel_stats_band b;
  b.source = los ? "3GPP TR 38.901 InH-Office LoS" : "3GPP TR 38.901 InH-Office NLoS";
  b.delay_spread_s = c.delay_spread_s;
  b.lg_delay_spread_sigma = los ? 0.18 : 0.10 * lf + 0.055;
  b.has_k_factor = los;
  b.k_factor_db = los ? c.k_factor_db : 0.0;
  b.k_factor_sigma_db = los ? 4.0 : 0.0;
  b.ap_azimuth_spread_deg = c.ap_azimuth_spread_deg;
  b.lg_ap_azimuth_spread_sigma = los ? 0.18 : 0.25;
  return b;
}

channel_stats_band published_band_of(const scenario& s) { return inh_office_band(s.clusters.los, s.carrier_hz); }

channel_stats measure_channel_stats(const scenario& s, std::size_t ap_index,
                                    std::size_t num_positions, std::uint64_t seed) {
  CSIPOS_CHECK(ap_index < s.aps.size() && num_positions > 0);
  // People keep walking for ten minutes; positions sample random instants of that.
  const double duration_s = 600.0;
  const channel_model model(s, seed, 0, duration_s);
  const auto& numerology = model.numerology();
  const double cp_s = numerology.cp_length / numerology.bandwidth_hz;
  const std::size_t num_pairs = static_cast<std::size_t>(s.aps[ap_index].num_rx * s.ue.num_tx);
  const std::size_t csi_size = static_cast<std::size_t>(numerology.num_subcarriers) * num_pairs;
  rng engine(derive_seed(seed, 77));

  std::vector<double> spread, excess, k_factor, azimuth_spread, gain, beyond, c1, c5, c30;
  const vec3& ap_centre = s.aps[ap_index].position_m;
  ray_set rays;
  std::vector<cf32> h(csi_size), h_moved(csi_size);
  for (std::size_t k = 0; k < num_positions; ++k) {
    // Keep 0.3 m from the area's border so displaced positions stay inside it.
    const pose p{engine.uniform(s.area.x_min + 0.3, s.area.x_max - 0.3),
                 engine.uniform(s.area.y_min + 0.3, s.area.y_max - 0.3),
                 engine.uniform(-std::numbers::pi, std::numbers::pi),
                 engine.uniform(0.0, duration_s)};
    model.rays(ap_index, p, rays);
    double total = 0.0, direct = 0.0, first_s = 1e9, last_s = 0.0;
    std::vector<double> power(rays.size()), delay(rays.size());
    for (std::size_t r = 0; r < rays.size(); ++r) {
      double pw = 0.0, len = 0.0;
      for (std::size_t q = 0; q < num_pairs; ++q) {
        pw += rays.amplitude(r)[q] * rays.amplitude(r)[q];
        len += rays.length_m(r)[q];
      }
      power[r] = pw / static_cast<double>(num_pairs);
      delay[r] = len / static_cast<double>(num_pairs) / speed_of_light_m_per_s;
      total += power[r];
      if (rays.kind(r) == ray_kind::direct) direct += power[r];
      first_s = std::min(first_s, delay[r]);
      last_s = std::max(last_s, delay[r]);
    }
    cf64 phasor_sum = 0.0;
    for (std::size_t r = 0; r < rays.size(); ++r) {
      const vec3 from = rays.arrival_point_m(r) - ap_centre;
      phasor_sum += power[r] * std::polar(1.0, std::atan2(from.y, from.x));
    }
    const double resultant = std::min(std::abs(phasor_sum) / total, 1.0);
    azimuth_spread.push_back(std::max(std::sqrt(-2.0 * std::log(resultant)), 1e-6) * 180.0 / std::numbers::pi);
    double mean_delay = 0.0, late = 0.0;
    for (std::size_t r = 0; r < rays.size(); ++r) {
      mean_delay += power[r] * delay[r] / total;
      if (delay[r] - first_s > cp_s) late += power[r];
    }
    double second = 0.0;
    for (std::size_t r = 0; r < rays.size(); ++r) second += power[r] * std::pow(delay[r] - mean_delay, 2) / total;
    spread.push_back(std::sqrt(second));
    excess.push_back(last_s - first_s);
    k_factor.push_back(power_to_db(std::max(direct, 1e-30) / std::max(total - direct, 1e-30)));
    beyond.push_back(late / total);

    model.clean_csi(ap_index, p, h, rays);
    double wideband = 0.0;
    for (int i : numerology.used_subcarriers) {
      for (std::size_t q = 0; q < num_pairs; ++q) wideband += std::norm(h[i * num_pairs + q]);
    }
    gain.push_back(power_to_db(wideband / static_cast<double>(numerology.used_subcarriers.size() * num_pairs)));

    const double direction = engine.uniform(0.0, two_pi);
    for (auto [d, out] : {std::pair{0.01, &c1}, std::pair{0.05, &c5}, std::pair{0.30, &c30}}) {
      pose q = p;
      q.x_m += d * std::cos(direction);
      q.y_m += d * std::sin(direction);
      model.clean_csi(ap_index, q, h_moved, rays);
      out->push_back(correlation(h, h_moved));
    }
  }
  channel_stats st;
  st.num_positions = num_positions;
  st.rms_delay_spread_s = median(spread);
  st.lg_delay_spread_sigma = lg_sigma(spread);
  st.k_factor_sigma_db = sigma(k_factor);
  st.ap_azimuth_spread_deg = median(azimuth_spread);
  st.lg_ap_azimuth_spread_sigma = lg_sigma(azimuth_spread);
  st.max_excess_delay_s = median(excess);
  st.k_factor_db = median(k_factor);
  st.path_gain_min_db = *std::min_element(gain.begin(), gain.end());
  st.path_gain_max_db = *std::max_element(gain.begin(), gain.end());
  double mean_beyond = 0.0;
  for (double b : beyond) mean_beyond += b / static_cast<double>(beyond.size());
  st.power_beyond_cp = mean_beyond;
  st.correlation_1cm = median(c1);
  st.correlation_5cm = median(c5);
  st.correlation_30cm = median(c30);
  return st;
}

}  // namespace csipos::sim
