// SPDX-License-Identifier: MIT
#include "csipos/sim/scenario.h"

#include "csipos/core/error.h"
#include "csipos/core/names.h"
#include "csipos/core/rng.h"
#include "csipos/core/units.h"

#include <cmath>
#include <array>
#include <numbers>
#include <span>

namespace csipos::sim {
namespace {

constexpr double half_pi = std::numbers::pi / 2.0;

std::string text(const vec3& v) { return fmt::format("({}, {}, {})", v.x, v.y, v.z); }

void check_inside(const room& r, const vec3& p, const std::string& field) {
  if (!contains(r, p)) {
    raise("{} = {} lies outside the {} x {} x {} m room", field, text(p), r.size_m.x, r.size_m.y,
          r.size_m.z);
  }
}

void check_positive(double v, const std::string& field) {
  if (!(v > 0.0) || !std::isfinite(v)) raise("{} = {}; must be > 0", field, v);
}

}  // namespace

void validate(const scenario& s) {
  for (int a = 0; a < 3; ++a) check_positive(s.room.size_m[a], "scenario.room.size_m");
  // An indoor room: beyond a kilometre the paths' phases (2 pi f d / c, 10^5 rad per km at 5 GHz)
  // leave double precision's reach for the tone-to-tone steps, and nothing indoors is that big.
  for (int a = 0; a < 3; ++a) {
    if (s.room.size_m[a] > max_room_side_m) {
      raise("scenario.room.size_m = ({}, {}, {}) m; each side must be at most {} m (an indoor room)", s.room.size_m.x, s.room.size_m.y,
            s.room.size_m.z, max_room_side_m);
    }
  }
  for (std::size_t i = 0; i < 6; ++i) {
    if (!(std::abs(s.room.reflection[i]) <= 1.0)) {
      raise("scenario.room.reflection[{}] = {}; must be in [-1, 1]", i, s.room.reflection[i]);
    }
  }
  for (std::size_t i = 0; i < 6; ++i) {
    if (!(s.room.permittivity[i] >= 1.0) || !std::isfinite(s.room.permittivity[i])) {
      raise("scenario.room.permittivity[{}] = {}; must be >= 1", i, s.room.permittivity[i]);
    }
  }
  try {
    numerology_of(s);
  } catch (const error& e) {
    raise("scenario.bandwidth_hz: {}", e.what());
  }
  check_positive(s.carrier_hz, "scenario.carrier_hz");
  // A radio carrier: every tone above 0 Hz, and at most 100 GHz (the phase model's double
  // precision and every Wi-Fi band lie well inside).
  if (!(s.carrier_hz >= s.bandwidth_hz && s.carrier_hz <= 100e9)) {
    raise("scenario.carrier_hz = {:g}; must be in [{:g}, 1e11] Hz (the bandwidth, so every tone is above 0 Hz, to 100 GHz)",
          s.carrier_hz, s.bandwidth_hz);
  }
  const auto& a = s.area;
  if (!(a.x_min < a.x_max && a.y_min < a.y_max) || a.x_min < 0.0 || a.y_min < 0.0 ||
      a.x_max > s.room.size_m.x || a.y_max > s.room.size_m.y) {
    raise("scenario.area = [{}, {}] x [{}, {}] m; must be non-empty and inside the room", a.x_min,
          a.x_max, a.y_min, a.y_max);
  }
  if (s.aps.empty()) raise("scenario.aps is empty; at least one AP is needed");
  for (std::size_t b = 0; b < s.aps.size(); ++b) {
    const auto& ap = s.aps[b];
    const std::string field = fmt::format("scenario.aps[{}]", b);
    // Checked here, before any directory is made: the dataset and the agents use the name.
    if (!valid_name(ap.name)) {
      raise("{}.name = '{}'; must be 1..64 printable characters without '/', '+', '#' or spaces (the name an agent publishes under)",
            field, ap.name);
    }
    check_inside(s.room, ap.position_m, field + ".position_m");
    if (ap.num_rx < 1 || ap.num_rx > 16) raise("{}.num_rx = {}; must be in [1, 16]", field, ap.num_rx);
    if (!(std::abs(ap.array_tilt_rad) <= std::numbers::pi / 2)) {
      raise("{}.array_tilt_rad = {}; must be in [-pi/2, pi/2]", field, ap.array_tilt_rad);
    }
    if (!(ap.antenna_spacing_m >= 0.0)) {
      raise("{}.antenna_spacing_m = {}; must be >= 0 (0: half a wavelength)", field,
            ap.antenna_spacing_m);
    }
  }
  if (s.ue.num_tx < 1 || s.ue.num_tx > 8) raise("scenario.ue.num_tx = {}; must be in [1, 8]", s.ue.num_tx);
  check_positive(s.ue.antenna_spacing_m, "scenario.ue.antenna_spacing_m");
  check_positive(s.ue.height_m, "scenario.ue.height_m");
  if (!std::isfinite(s.ue.fixed_yaw_rad)) raise("scenario.ue.fixed_yaw_rad = {}; must be finite", s.ue.fixed_yaw_rad);
  if (s.ue.height_m >= s.room.size_m.z) {
    raise("scenario.ue.height_m = {}; must be below the ceiling ({} m)", s.ue.height_m, s.room.size_m.z);
  }
  for (std::size_t i = 0; i < s.scatterers.size(); ++i) {
    const std::string field = fmt::format("scenario.scatterers[{}]", i);
    check_inside(s.room, s.scatterers[i].position_m, field + ".position_m");
    check_positive(s.scatterers[i].rcs_m2, field + ".rcs_m2");
  }
  for (std::size_t i = 0; i < s.blockers.size(); ++i) {
    const auto& p = s.blockers[i];
    const std::string field = fmt::format("scenario.blockers[{}]", i);
    check_positive(p.half_width_m, field + ".half_width_m");
    check_positive(p.half_height_m, field + ".half_height_m");
    check_positive(p.edge_width_m, field + ".edge_width_m");
    if (!(p.attenuation_db >= 0.0)) raise("{}.attenuation_db = {}; must be >= 0", field, p.attenuation_db);
    if (std::abs(norm(p.axis_u) - 1.0) > 1e-6 || std::abs(norm(p.axis_v) - 1.0) > 1e-6 ||
        std::abs(dot(p.axis_u, p.axis_v)) > 1e-6) {
      raise("{}.axis_u / axis_v must be orthonormal", field);
    }
  }
  const auto& pe = s.people;
  if (pe.count < 0 || pe.count > 16) raise("scenario.people.count = {}; must be in [0, 16]", pe.count);
  if (pe.count > 0) {
    check_positive(pe.speed_m_per_s, "scenario.people.speed_m_per_s");
    check_positive(pe.radius_m, "scenario.people.radius_m");
    check_positive(pe.height_m, "scenario.people.height_m");
    check_positive(pe.rcs_m2, "scenario.people.rcs_m2");
    if (!(pe.attenuation_db >= 0.0)) raise("scenario.people.attenuation_db = {}; must be >= 0", pe.attenuation_db);
  }
  if (s.max_reflection_order < 0 || s.max_reflection_order > 6) {
    raise("scenario.max_reflection_order = {}; must be in [0, 6]", s.max_reflection_order);
  }
  if (s.clusters.enabled) validate(s.clusters, "scenario.clusters");
  validate(s.impairments);
  validate(s.train_trajectory, s.area);
  validate(s.test_trajectory, s.area);
  if (s.train_trajectory.kind != trajectory_kind::random_walk &&
      s.train_trajectory.kind != trajectory_kind::uniform) {
    raise("scenario.train_trajectory.kind = {}; training paths must be random-walk or uniform",
          to_string(s.train_trajectory.kind));
  }
  if (s.default_num_train < 1 || s.default_num_test < 1) {
    raise("scenario.default_num_train / default_num_test must be >= 1");
  }
}

const char* to_string(ofdm_format f) { return f == ofdm_format::he ? "he" : "vht"; }

ofdm_format ofdm_format_from_string(const std::string& name) {
  if (name == "vht") return ofdm_format::vht;
  if (name == "he") return ofdm_format::he;
  raise("unknown OFDM format '{}'; must be vht or he", name);
}

ofdm_numerology numerology_of(const scenario& s) {
  return s.format == ofdm_format::he ? he_numerology(s.bandwidth_hz, s.carrier_hz) : vht_numerology(s.bandwidth_hz, s.carrier_hz);
}

// ---------------------------------------------------------------------------------------------
// Presets. Furniture is drawn once from a fixed layout seed and then belongs to the preset, so
// train and test campaigns (and every --seed) see the same room, as in a real measurement.

namespace {

// Surface materials of ITU-R P.2040 Table 3 at 5.2 GHz: relative permittivity a f^b (b = 0 for
// these). The conductivity term, 17.98 c f^d / f, moves |Gamma| by < 0.01 and is left out.
// Ceramic tiles are not in the table; ceramic has eps ~ 6, as glass (6.31).
struct material {
  double permittivity;
  // The coefficient at normal incidence, for the fixed model.
  double normal_reflection() const { return fresnel_te(permittivity, 1.0); }
};
constexpr material concrete{5.24}, brick{3.91}, plasterboard{2.73}, floorboard{3.66},
    ceiling_board{1.48}, ceramic_tile{6.31};

// A room of those materials (x_min, x_max, y_min, y_max, floor, ceiling), Fresnel reflections.
room room_of(const vec3& size_m, const std::array<material, 6>& surfaces) {
  room r;
  r.size_m = size_m;
  r.model = reflection_model::fresnel;
  for (std::size_t i = 0; i < 6; ++i) {
    r.permittivity[i] = surfaces[i].permittivity;
    r.reflection[i] = surfaces[i].normal_reflection();
  }
  return r;
}

// Furniture keeps furniture_clearance_m from every AP: an AP is mounted clear of objects (a
// cabinet 20 cm in front of the array would outshine the direct path).
constexpr double furniture_clearance_m = 1.0;

std::vector<point_scatterer> furnish(const room& r, const area_rect& area, std::span<const ap_config> aps,
                                     int count, double rcs_min, double rcs_max, std::uint64_t layout_seed) {
  rng engine(layout_seed);
  std::vector<point_scatterer> out;
  while (static_cast<int>(out.size()) < count) {
    const vec3 p{engine.uniform(0.1, r.size_m.x - 0.1), engine.uniform(0.1, r.size_m.y - 0.1),
                 engine.uniform(0.1, std::min(2.0, r.size_m.z - 0.1))};
    const bool in_area = p.x > area.x_min - 0.2 && p.x < area.x_max + 0.2 &&
                         p.y > area.y_min - 0.2 && p.y < area.y_max + 0.2;
    if (in_area) continue;
    bool near_ap = false;
    for (const auto& ap : aps) near_ap = near_ap || distance(ap.position_m, p) < furniture_clearance_m;
    if (near_ap) continue;
    const double rcs = rcs_min * std::pow(rcs_max / rcs_min, engine.uniform());
    out.push_back({p, rcs, engine.uniform(0.0, two_pi)});
  }
  return out;
}

scenario lab_los() {
  scenario s;
  s.name = "lab-los";
  s.description =
      "(a) single-point LoS lab: 2.5 x 3.8 m area in a 6 x 7 x 3 m lab, one 4-antenna AP at the "
      "side of the area, two people walking; test path: VIP letters";
  s.room = room_of({6.0, 7.0, 3.0}, {plasterboard, plasterboard, plasterboard, plasterboard, concrete, ceiling_board});
  s.area = {1.6, 1.6, 4.1, 5.4};
  s.aps = {ap_config{.name = "AP1", .position_m = {0.6, 3.5, 1.0}, .array_azimuth_rad = half_pi}};
  s.scatterers = furnish(s.room, s.area, s.aps, 16, 0.2, 2.0, 0xA11);
  s.people.count = 2;
  s.test_trajectory.kind = trajectory_kind::vip;
  s.clusters = inh_office_clusters(true, s.carrier_hz);
  s.clusters.layout_seed = 0xA11;
  return s;
}

room living_room() { return room_of({5.0, 6.5, 2.6}, {brick, brick, brick, brick, floorboard, plasterboard}); }
area_rect living_room_area() { return {1.2, 1.0, 4.2, 5.5}; }

scenario livingroom_nlos() {
  scenario s;
  s.name = "livingroom-nlos";
  s.description =
      "(b) single-point non-LoS living room: 3 x 4.5 m area, AP1 on the long wall behind a TV "
      "(25 dB panel), one person walking; test path: VIP letters";
  s.room = living_room();
  s.area = living_room_area();
  s.aps = {ap_config{.name = "AP1", .position_m = {0.35, 3.25, 0.9}, .array_azimuth_rad = half_pi}};
  s.blockers = {panel_blocker{{0.55, 3.25, 0.95}, {0, 1, 0}, {0, 0, 1}, 0.65, 0.4, 25.0, 0.1}};
  s.scatterers = furnish(s.room, s.area, s.aps, 14, 0.2, 2.0, 0xB22);
  s.people.count = 1;
  s.test_trajectory.kind = trajectory_kind::vip;
  s.clusters = inh_office_clusters(false, s.carrier_hz);
  s.clusters.layout_seed = 0xB22;
  return s;
}

scenario kitchen_nlos() {
  scenario s;
  s.name = "kitchen-nlos";
  s.description =
      "(c) single-point non-LoS kitchen: 1.75 x 2 m area, AP1 behind a partition with cabinets "
      "(12 dB), tiled walls and metal appliances; test rows: a random 20 % hold-out";
  s.room = room_of({3.2, 3.8, 2.6}, {ceramic_tile, ceramic_tile, ceramic_tile, ceramic_tile, ceramic_tile, plasterboard});
  s.area = {0.9, 1.0, 2.65, 3.0};
  s.aps = {ap_config{.name = "AP1", .position_m = {0.3, 2.0, 0.9}, .array_azimuth_rad = half_pi}};
  s.blockers = {panel_blocker{{0.6, 1.9, 1.1}, {0, 1, 0}, {0, 0, 1}, 1.7, 1.1, 12.0, 0.1}};
  s.scatterers = furnish(s.room, s.area, s.aps, 10, 0.5, 5.0, 0xC33);
  s.people.count = 1;
  s.test_trajectory.kind = trajectory_kind::holdout;
  s.clusters = inh_office_clusters(false, s.carrier_hz);
  s.clusters.layout_seed = 0xC33;
  return s;
}

scenario livingroom_multipoint() {
  scenario s;
  s.name = "livingroom-multipoint";
  s.description =
      "(d) multi-point LoS living room: 3 x 4.5 m area, AP1 on the long wall, AP2 on the short "
      "wall, no TV in the way; test path: a rectangle";
  s.room = living_room();
  s.area = living_room_area();
  s.aps = {ap_config{.name = "AP1", .position_m = {0.35, 3.25, 0.9}, .array_azimuth_rad = half_pi},
           ap_config{.name = "AP2", .position_m = {2.7, 6.15, 1.0}, .array_azimuth_rad = 0.0}};
  s.scatterers = furnish(s.room, s.area, s.aps, 14, 0.2, 2.0, 0xB22);
  s.people.count = 1;
  s.test_trajectory.kind = trajectory_kind::rectangle;
  s.clusters = inh_office_clusters(true, s.carrier_hz);
  s.clusters.layout_seed = 0xD44;
  return s;
}

}  // namespace

std::vector<std::string> preset_names() {
  return {"lab-los", "livingroom-nlos", "kitchen-nlos", "livingroom-multipoint"};
}

scenario preset(std::string_view name) {
  if (name == "lab-los") return lab_los();
  if (name == "livingroom-nlos") return livingroom_nlos();
  if (name == "kitchen-nlos") return kitchen_nlos();
  if (name == "livingroom-multipoint") return livingroom_multipoint();
  raise("unknown scenario '{}'; presets are {}", name, fmt::join(preset_names(), ", "));
}

}  // namespace csipos::sim
