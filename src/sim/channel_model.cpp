// SPDX-License-Identifier: MIT
#include "csipos/sim/channel_model.h"

#include "csipos/core/check.h"
#include "csipos/core/rng.h"
#include "csipos/core/units.h"
#include "csipos/sim/blocker.h"
#include "csipos/sim/frequency_response.h"
#include "csipos/sim/impairments.h"

#include <algorithm>
#include <cmath>

namespace csipos::sim {
namespace {

// Stream ids under a campaign seed.
constexpr std::uint64_t people_stream = 1;
constexpr std::uint64_t rx_phase_stream = 2;
constexpr std::uint64_t packet_stream_base = 1'000;
// Cluster layouts: one stream per AP under the layout seed (not the campaign seed).
constexpr std::uint64_t cluster_stream_base = 500;
constexpr double person_chest_height_m = 1.2;
// (4 pi)^1.5 of the bistatic scattering amplitude lambda sqrt(rcs) / ((4 pi)^1.5 d1 d2).
const double four_pi_pow_1_5 = std::pow(4.0 * std::numbers::pi, 1.5);

}  // namespace

std::vector<vec3> ap_antenna_positions(const scenario& s, std::size_t ap_index) {
  const auto& ap = s.aps.at(ap_index);
  const double spacing =
      ap.antenna_spacing_m > 0.0 ? ap.antenna_spacing_m : 0.5 * wavelength_m(s.carrier_hz);
  const double c = std::cos(ap.array_tilt_rad);
  const vec3 axis{c * std::cos(ap.array_azimuth_rad), c * std::sin(ap.array_azimuth_rad),
                  std::sin(ap.array_tilt_rad)};
  std::vector<vec3> out;
  for (int n = 0; n < ap.num_rx; ++n) {
    out.push_back(ap.position_m + axis * ((n - 0.5 * (ap.num_rx - 1)) * spacing));
  }
  return out;
}

std::vector<vec3> ue_antenna_positions(const scenario& s, const pose& p) {
  const vec3 centre{p.x_m, p.y_m, s.ue.height_m};
  const double yaw = s.ue.turns_with_robot ? p.heading_rad : s.ue.fixed_yaw_rad;
  const vec3 across{-std::sin(yaw), std::cos(yaw), 0.0};
  std::vector<vec3> out;
  for (int m = 0; m < s.ue.num_tx; ++m) {
    out.push_back(centre + across * ((m - 0.5 * (s.ue.num_tx - 1)) * s.ue.antenna_spacing_m));
  }
  return out;
}

channel_model::channel_model(scenario s, std::uint64_t seed, int campaign, double duration_s)
    : scenario_(std::move(s)),
      numerology_(numerology_of(scenario_)),
      wavelength_m_(wavelength_m(scenario_.carrier_hz)),
      campaign_seed_(derive_seed(seed, static_cast<std::uint64_t>(campaign))),
      images_(image_indices(scenario_.room, scenario_.max_reflection_order)) {
  validate(scenario_);
  // Receive-chain phases belong to the AP's radio session, not to one campaign: the train and
  // test campaigns of one seed share them, as recordings made without restarting the AP do.
  rng phase_engine(derive_seed(seed, rx_phase_stream));
  for (std::size_t b = 0; b < scenario_.aps.size(); ++b) {
    ap_antennas_.push_back(ap_antenna_positions(scenario_, b));
    rx_phases_.push_back(
        draw_rx_chain_phases(scenario_.impairments, scenario_.aps[b].num_rx, phase_engine));
    // The room's clusters are part of its layout: the same for every campaign and seed. Their
    // statistics hold at the reference position, the centre of the area at antenna height.
    if (scenario_.clusters.enabled) {
      const auto& a = scenario_.area;
      const vec3 reference{0.5 * (a.x_min + a.x_max), 0.5 * (a.y_min + a.y_max), scenario_.ue.height_m};
      cluster_rays_.push_back(draw_cluster_rays(
          scenario_.clusters, scenario_.room, scenario_.aps[b].position_m, reference, wavelength_m_,
          derive_seed(static_cast<std::uint64_t>(scenario_.clusters.layout_seed), cluster_stream_base + b)));
    } else {
      cluster_rays_.emplace_back();
    }
  }
  // People walk over the whole floor (0.3 m from the walls), one pose every people_step_s_.
  const auto& r = scenario_.room;
  const area_rect floor{0.3, 0.3, r.size_m.x - 0.3, r.size_m.y - 0.3};
  trajectory_config walk;
  walk.speed_m_per_s = scenario_.people.speed_m_per_s;
  walk.packet_rate_hz = 1.0 / people_step_s_;
  walk.turn_rate_rad_per_s = 6.0;
  walk.mean_leg_m = 2.0;
  const auto steps = static_cast<std::size_t>(std::ceil(std::max(duration_s, 0.0) / people_step_s_)) + 2;
  for (int k = 0; k < scenario_.people.count; ++k) {
    rng engine(derive_seed(derive_seed(campaign_seed_, people_stream), static_cast<std::uint64_t>(k)));
    people_walks_.push_back(random_walk_trajectory(floor, steps, walk, engine));
  }
}

std::vector<cylinder_blocker> channel_model::people_at(double time_s) const {
  std::vector<cylinder_blocker> out;
  const auto& pe = scenario_.people;
  for (const auto& walk : people_walks_) {
    const double u = std::clamp(time_s / people_step_s_, 0.0, static_cast<double>(walk.size() - 1));
    const auto i = std::min(static_cast<std::size_t>(u), walk.size() - 2);
    const double f = u - static_cast<double>(i);
    const vec3 base{walk[i].x_m + f * (walk[i + 1].x_m - walk[i].x_m),
                    walk[i].y_m + f * (walk[i + 1].y_m - walk[i].y_m), 0.0};
    out.push_back({base, pe.radius_m, pe.height_m, pe.attenuation_db, 0.08});
  }
  return out;
}

void channel_model::rays(std::size_t ap_index, const pose& p, ray_set& out) const {
  const auto& s = scenario_;
  const auto& rx = ap_antennas_.at(ap_index);
  const auto tx = ue_antenna_positions(s, p);
  const std::size_t num_rx = rx.size(), num_tx = tx.size();
  out.reset(num_rx * num_tx);
  const vec3 ue_centre{p.x_m, p.y_m, s.ue.height_m};
  const vec3& ap_centre = s.aps[ap_index].position_m;
  const auto people = people_at(p.time_s);
  const double free_space = wavelength_m_ / (4.0 * std::numbers::pi);

  // Specular paths. Lengths are exact per antenna pair (the image of each UE antenna);
  // blockage, a smooth function of geometry, is evaluated once on the centre-to-centre path.
  // Scratch reused across rays (and across calls on one thread): no allocation per ray.
  thread_local std::vector<vec3> polyline;
  std::vector<vec3> tx_images(num_tx);
  for (const auto& index : images_) {
    polyline.clear();
    polyline.push_back(ue_centre);
    append_reflection_points(s.room, index, ue_centre, ap_centre, polyline);
    polyline.push_back(ap_centre);
    const double blocked = transmission(s.blockers, people, polyline);
    const std::size_t k = out.add(index.order == 0 ? ray_kind::direct : ray_kind::reflected,
                                  index.order, 0.0, polyline[polyline.size() - 2]);
    auto length = out.length_m(k);
    auto amplitude = out.amplitude(k);
    for (std::size_t m = 0; m < num_tx; ++m) tx_images[m] = image_position(s.room, index, tx[m]);
    // Incidence angles, like blockage, from the centre-to-centre path.
    const double gain =
        reflection_gain(s.room, index, ap_centre - image_position(s.room, index, ue_centre));
    for (std::size_t n = 0; n < num_rx; ++n) {
      for (std::size_t m = 0; m < num_tx; ++m) {
        const double d = distance(rx[n], tx_images[m]);
        length[n * num_tx + m] = d;
        amplitude[n * num_tx + m] = gain * blocked * free_space / d;
      }
    }
  }

  // Single-bounce scattering off furniture and people (a person does not shadow itself).
  auto add_scatterer = [&](const vec3& where, double rcs_m2, double phase_rad,
                           std::span<const cylinder_blocker> shadowing) {
    const vec3 path[3] = {ue_centre, where, ap_centre};
    const double blocked = transmission(s.blockers, shadowing, path);
    const double scale = wavelength_m_ * std::sqrt(rcs_m2) / four_pi_pow_1_5 * blocked;
    const std::size_t k = out.add(ray_kind::scattered, 0, phase_rad, where);
    auto length = out.length_m(k);
    auto amplitude = out.amplitude(k);
    for (std::size_t n = 0; n < num_rx; ++n) {
      const double d2 = distance(where, rx[n]);
      for (std::size_t m = 0; m < num_tx; ++m) {
        const double d1 = distance(tx[m], where);
        length[n * num_tx + m] = d1 + d2;
        amplitude[n * num_tx + m] = scale / (d1 * d2);
      }
    }
  };
  for (const auto& sc : s.scatterers) add_scatterer(sc.position_m, sc.rcs_m2, sc.phase_rad, people);
  std::vector<cylinder_blocker> others;
  for (std::size_t i = 0; i < people.size(); ++i) {
    others.assign(people.begin(), people.end());
    others.erase(others.begin() + static_cast<std::ptrdiff_t>(i));
    const vec3 chest{people[i].base_m.x, people[i].base_m.y, person_chest_height_m};
    // A body's scattering phase is fixed per person; its motion changes the path length.
    add_scatterer(chest, s.people.rcs_m2, 0.7 * static_cast<double>(i + 1), others);
  }

  // The cluster component: amplitude follows spherical spreading over the unfolded length.
  // People shadow each ray's two real segments (the virtual middle stands for bounces
  // elsewhere); the fixed panels do not, because the clusters' statistics are those of the
  // room's LoS / NLoS condition, which already includes them.
  const std::span<const panel_blocker> no_panels;
  for (const auto& cr : cluster_rays_[ap_index]) {
    const vec3 near_ue[2] = {ue_centre, cr.first_bounce_m};
    const vec3 near_ap[2] = {cr.last_bounce_m, ap_centre};
    const double blocked = people.empty() ? 1.0
                                          : transmission(no_panels, people, near_ue) *
                                                transmission(no_panels, people, near_ap);
    const double scale = cr.reference_amplitude * cr.reference_length_m * blocked /
                         unfolded_length_m(cr, ue_centre, ap_centre);
    const std::size_t k = out.add(ray_kind::clustered, 0, cr.phase_rad, cr.last_bounce_m);
    auto length = out.length_m(k);
    auto amplitude = out.amplitude(k);
    for (std::size_t n = 0; n < num_rx; ++n) {
      const double d2 = cr.middle_length_m + distance(cr.last_bounce_m, rx[n]);
      for (std::size_t m = 0; m < num_tx; ++m) {
        length[n * num_tx + m] = distance(tx[m], cr.first_bounce_m) + d2;
        amplitude[n * num_tx + m] = scale;
      }
    }
  }
}

void channel_model::clean_csi(std::size_t ap_index, const pose& p, std::span<cf32> csi,
                              ray_set& scratch) const {
  rays(ap_index, p, scratch);
  synthesize_frequency_response(scratch, numerology_, scenario_.aps[ap_index].num_rx,
                                scenario_.ue.num_tx, csi);
}

void channel_model::measured_csi(std::size_t ap_index, const pose& p, std::uint64_t sample_index,
                                 std::span<cf32> csi, ray_set& scratch) const {
  clean_csi(ap_index, p, csi, scratch);
  rng engine(derive_seed(derive_seed(campaign_seed_, packet_stream_base + ap_index), sample_index));
  const auto packet = draw_packet_impairments(scenario_.impairments, engine);
  apply_impairments(csi, numerology_, scenario_.aps[ap_index].num_rx, scenario_.ue.num_tx,
                    scenario_.impairments, packet, rx_phases_[ap_index], engine);
}

}  // namespace csipos::sim
