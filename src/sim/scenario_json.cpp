// SPDX-License-Identifier: MIT
// Scenario <-> JSON. One field list (describe_fields) drives both directions, so the writer and
// the reader cannot drift apart. The reader is strict: unknown fields and wrong types are errors
// that name the file and the field path.
#include "csipos/core/error.h"
#include "csipos/sim/scenario.h"

#include <nlohmann/json.hpp>

#include <limits>
#include <utility>

#include <set>

namespace csipos::sim {
namespace {

using json = nlohmann::ordered_json;

class json_writer {
 public:
  explicit json_writer(json& node) : node_(node) {}

  template <typename T>
  void field(const char* key, T& value) {
    node_[key] = to_value(value);
  }
  template <typename Fn>
  void object(const char* key, Fn&& describe) {
    json sub = json::object();
    json_writer w(sub);
    describe(w);
    node_[key] = std::move(sub);
  }
  template <typename T, typename Fn>
  void list(const char* key, std::vector<T>& items, Fn&& describe) {
    json arr = json::array();
    for (auto& item : items) {
      json sub = json::object();
      json_writer w(sub);
      describe(w, item);
      arr.push_back(std::move(sub));
    }
    node_[key] = std::move(arr);
  }

 private:
  static json to_value(const vec3& v) { return json::array({v.x, v.y, v.z}); }
  static json to_value(const trajectory_kind& k) { return to_string(k); }
  static json to_value(const reflection_model& m) { return to_string(m); }
  static json to_value(const ofdm_format& f) { return to_string(f); }
  template <typename T>
  static json to_value(const T& v) { return v; }
  json& node_;
};

class json_reader {
 public:
  json_reader(const json& node, std::string path, std::string_view origin)
      : node_(node), path_(std::move(path)), origin_(origin) {
    if (!node_.is_object()) fail(path_, "must be an object");
  }

  template <typename T>
  void field(const char* key, T& value) {
    if (!node_.contains(key)) return;
    seen_.insert(key);
    const std::string where = path_ + "." + key;
    try {
      from_value(node_.at(key), value, where);
    } catch (const json::exception&) {
      fail(where, "has the wrong type");
    }
  }
  template <typename Fn>
  void object(const char* key, Fn&& describe) {
    if (!node_.contains(key)) return;
    seen_.insert(key);
    json_reader r(node_.at(key), path_ + "." + key, origin_);
    describe(r);
    r.finish();
  }
  template <typename T, typename Fn>
  void list(const char* key, std::vector<T>& items, Fn&& describe) {
    if (!node_.contains(key)) return;
    seen_.insert(key);
    const json& arr = node_.at(key);
    const std::string where = path_ + "." + key;
    if (!arr.is_array()) fail(where, "must be a list");
    // A list replaces the base's list whole; each element starts from defaults.
    items.assign(arr.size(), T{});
    for (std::size_t i = 0; i < arr.size(); ++i) {
      json_reader r(arr[i], fmt::format("{}[{}]", where, i), origin_);
      describe(r, items[i]);
      r.finish();
    }
  }
  void ignore(const char* key) { seen_.insert(key); }
  void finish() const {
    for (const auto& [key, value] : node_.items()) {
      if (!seen_.contains(key)) fail(path_ + "." + key, "is not a known field");
    }
  }

 private:
  [[noreturn]] void fail(const std::string& where, const char* what) const {
    raise("cannot read scenario '{}': {} {}", origin_, where, what);
  }
  void from_value(const json& j, vec3& v, const std::string& where) const {
    if (!j.is_array() || j.size() != 3) fail(where, "must be a list of 3 numbers");
    v = {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()};
  }
  void from_value(const json& j, trajectory_kind& k, const std::string& where) const {
    try {
      k = trajectory_kind_from_string(j.get<std::string>());
    } catch (const error& e) {
      raise("cannot read scenario '{}': {}: {}", origin_, where, e.what());
    }
  }
  void from_value(const json& j, reflection_model& m, const std::string& where) const {
    try {
      m = reflection_model_from_string(j.get<std::string>());
    } catch (const error& e) {
      raise("cannot read scenario '{}': {}: {}", origin_, where, e.what());
    }
  }
  void from_value(const json& j, ofdm_format& f, const std::string& where) const {
    try {
      f = ofdm_format_from_string(j.is_string() ? j.get<std::string>() : std::string(j.dump()));
    } catch (const error& e) {
      raise("cannot read scenario '{}': {}: {}", origin_, where, e.what());
    }
  }
  void from_value(const json& j, double& v, const std::string& where) const {
    if (!j.is_number()) fail(where, "must be a number");
    v = j.get<double>();
  }
  void from_value(const json& j, int& v, const std::string& where) const {
    if (!j.is_number_integer()) fail(where, "must be an integer");
    // In the range of its type: 2^32 + 100 is a damaged (or hostile) file, not 100.
    const bool fits = j.is_number_unsigned() ? std::in_range<int>(j.get<std::uint64_t>()) : std::in_range<int>(j.get<std::int64_t>());
    if (!fits) raise("cannot read scenario '{}': {} = {} is outside the integers this field takes (up to {})", origin_, where, j.dump(),
                     std::numeric_limits<int>::max());
    v = j.get<int>();
  }
  void from_value(const json& j, bool& v, const std::string& where) const {
    if (!j.is_boolean()) fail(where, "must be true or false");
    v = j.get<bool>();
  }
  template <typename T>
  void from_value(const json& j, T& v, const std::string&) const {
    v = j.get<T>();
  }

  const json& node_;
  std::string path_;
  std::string_view origin_;
  std::set<std::string> seen_;
};

template <typename V>
void describe_trajectory(V& v, trajectory_config& t) {
  v.field("kind", t.kind);
  v.field("speed_m_per_s", t.speed_m_per_s);
  v.field("packet_rate_hz", t.packet_rate_hz);
  v.field("turn_rate_rad_per_s", t.turn_rate_rad_per_s);
  v.field("mean_leg_m", t.mean_leg_m);
  v.field("inset_m", t.inset_m);
}

template <typename V>
void describe_fields(V& v, scenario& s) {
  v.field("name", s.name);
  v.field("description", s.description);
  v.object("room", [&](V& r) {
    r.field("size_m", s.room.size_m);
    r.field("reflection", s.room.reflection);
    r.field("model", s.room.model);
    r.field("permittivity", s.room.permittivity);
  });
  v.field("carrier_hz", s.carrier_hz);
  v.field("bandwidth_hz", s.bandwidth_hz);
  v.field("format", s.format);
  v.object("area", [&](V& a) {
    a.field("x_min", s.area.x_min);
    a.field("y_min", s.area.y_min);
    a.field("x_max", s.area.x_max);
    a.field("y_max", s.area.y_max);
  });
  v.list("aps", s.aps, [](V& a, ap_config& ap) {
    a.field("name", ap.name);
    a.field("position_m", ap.position_m);
    a.field("array_azimuth_rad", ap.array_azimuth_rad);
    a.field("array_tilt_rad", ap.array_tilt_rad);
    a.field("num_rx", ap.num_rx);
    a.field("antenna_spacing_m", ap.antenna_spacing_m);
  });
  v.object("ue", [&](V& u) {
    u.field("num_tx", s.ue.num_tx);
    u.field("antenna_spacing_m", s.ue.antenna_spacing_m);
    u.field("height_m", s.ue.height_m);
    u.field("turns_with_robot", s.ue.turns_with_robot);
    u.field("fixed_yaw_rad", s.ue.fixed_yaw_rad);
  });
  v.list("scatterers", s.scatterers, [](V& a, point_scatterer& p) {
    a.field("position_m", p.position_m);
    a.field("rcs_m2", p.rcs_m2);
    a.field("phase_rad", p.phase_rad);
  });
  v.list("blockers", s.blockers, [](V& a, panel_blocker& p) {
    a.field("centre_m", p.centre_m);
    a.field("axis_u", p.axis_u);
    a.field("axis_v", p.axis_v);
    a.field("half_width_m", p.half_width_m);
    a.field("half_height_m", p.half_height_m);
    a.field("attenuation_db", p.attenuation_db);
    a.field("edge_width_m", p.edge_width_m);
  });
  v.object("people", [&](V& p) {
    p.field("count", s.people.count);
    p.field("speed_m_per_s", s.people.speed_m_per_s);
    p.field("radius_m", s.people.radius_m);
    p.field("height_m", s.people.height_m);
    p.field("attenuation_db", s.people.attenuation_db);
    p.field("rcs_m2", s.people.rcs_m2);
  });
  v.field("max_reflection_order", s.max_reflection_order);
  v.object("clusters", [&](V& c) {
    auto& k = s.clusters;
    c.field("enabled", k.enabled);
    c.field("los", k.los);
    c.field("num_clusters", k.num_clusters);
    c.field("rays_per_cluster", k.rays_per_cluster);
    c.field("delay_spread_s", k.delay_spread_s);
    c.field("delay_scaling", k.delay_scaling);
    c.field("k_factor_db", k.k_factor_db);
    c.field("cluster_shadowing_db", k.cluster_shadowing_db);
    c.field("ap_azimuth_spread_deg", k.ap_azimuth_spread_deg);
    c.field("ap_zenith_spread_deg", k.ap_zenith_spread_deg);
    c.field("ue_azimuth_spread_deg", k.ue_azimuth_spread_deg);
    c.field("ue_zenith_spread_deg", k.ue_zenith_spread_deg);
    c.field("cluster_ap_azimuth_spread_deg", k.cluster_ap_azimuth_spread_deg);
    c.field("cluster_ap_zenith_spread_deg", k.cluster_ap_zenith_spread_deg);
    c.field("cluster_ue_azimuth_spread_deg", k.cluster_ue_azimuth_spread_deg);
    c.field("cluster_ue_zenith_spread_deg", k.cluster_ue_zenith_spread_deg);
    c.field("power_db", k.power_db);
    c.field("layout_seed", k.layout_seed);
  });
  v.object("impairments", [&](V& i) {
    auto& c = s.impairments;
    i.field("timing_offset", c.timing_offset);
    i.field("timing_offset_max_samples", c.timing_offset_max_samples);
    i.field("sampling_rate_offset", c.sampling_rate_offset);
    i.field("sfo_slope_std_samples", c.sfo_slope_std_samples);
    i.field("common_phase", c.common_phase);
    i.field("agc", c.agc);
    i.field("agc_range_db", c.agc_range_db);
    i.field("noise", c.noise);
    i.field("snr_db", c.snr_db);
    i.field("rx_chain_phase", c.rx_chain_phase);
  });
  v.object("train_trajectory", [&](V& t) { describe_trajectory(t, s.train_trajectory); });
  v.object("test_trajectory", [&](V& t) { describe_trajectory(t, s.test_trajectory); });
  v.field("default_num_train", s.default_num_train);
  v.field("default_num_test", s.default_num_test);
}

}  // namespace

std::string to_json(const scenario& s) {
  json root = json::object();
  json_writer w(root);
  scenario copy = s;
  describe_fields(w, copy);
  return root.dump(2) + "\n";
}

scenario scenario_from_json(std::string_view json_text, std::string_view origin) {
  json root;
  try {
    root = json::parse(json_text);
  } catch (const json::parse_error& e) {
    raise("cannot read scenario '{}': invalid JSON at byte {}", origin, e.byte);
  } catch (const json::exception& e) {  // e.g. a number beyond a double's range (1e999)
    std::string what = e.what();
    if (const auto at = what.find("] "); at != std::string::npos) what = what.substr(at + 2);
    raise("cannot read scenario '{}': {}", origin, what);
  }
  scenario s;
  if (root.is_object() && root.contains("preset")) {
    if (!root["preset"].is_string()) raise("cannot read scenario '{}': preset must be a string", origin);
    s = preset(root["preset"].get<std::string>());
  }
  json_reader r(root, "scenario", origin);
  r.ignore("preset");
  describe_fields(r, s);
  r.finish();
  return s;
}

}  // namespace csipos::sim
