// SPDX-License-Identifier: MIT
#include "csipos/sim/trajectory.h"

#include "csipos/core/check.h"
#include "csipos/core/error.h"
#include "csipos/core/units.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace csipos::sim {

std::string to_string(trajectory_kind kind) {
  switch (kind) {
    case trajectory_kind::random_walk: return "random-walk";
    case trajectory_kind::vip: return "vip";
    case trajectory_kind::rectangle: return "rectangle";
    case trajectory_kind::holdout: return "holdout";
    case trajectory_kind::uniform: return "uniform";
  }
  return "?";
}

trajectory_kind trajectory_kind_from_string(const std::string& name) {
  for (auto k : {trajectory_kind::random_walk, trajectory_kind::vip, trajectory_kind::rectangle,
                 trajectory_kind::holdout, trajectory_kind::uniform}) {
    if (to_string(k) == name) return k;
  }
  raise("unknown trajectory kind '{}'; must be random-walk, vip, rectangle, holdout or uniform",
        name);
}

void validate(const trajectory_config& c, const area_rect& area) {
  auto positive = [](double v, const char* field) {
    if (!(v > 0.0) || !std::isfinite(v)) raise("trajectory_config::{} = {}; must be > 0", field, v);
  };
  positive(c.speed_m_per_s, "speed_m_per_s");
  positive(c.packet_rate_hz, "packet_rate_hz");
  // The campaign's clock (people, blockers) is sampled over rows / rate seconds: below one packet
  // per 100 s its arrays would outgrow the machine for any useful row count.
  if (c.packet_rate_hz < 0.01 || c.packet_rate_hz > 1e5) {
    raise("trajectory_config::packet_rate_hz = {}; must be in [0.01, 1e5] packets per second", c.packet_rate_hz);
  }
  positive(c.turn_rate_rad_per_s, "turn_rate_rad_per_s");
  positive(c.mean_leg_m, "mean_leg_m");
  if (!(c.inset_m >= 0.0) || 2.0 * c.inset_m >= std::min(area.width(), area.depth())) {
    raise("trajectory_config::inset_m = {}; must be >= 0 and leave room inside the {} x {} m area",
          c.inset_m, area.width(), area.depth());
  }
}

namespace {

double wrap_angle(double a) { return std::remainder(a, two_pi); }

}  // namespace

std::vector<pose> random_walk_trajectory(const area_rect& area, std::size_t num_samples,
                                         const trajectory_config& c, rng& engine) {
  std::vector<pose> out;
  out.reserve(num_samples);
  const double dt = 1.0 / c.packet_rate_hz;
  const double step = c.speed_m_per_s * dt;
  const double turn_step = c.turn_rate_rad_per_s * dt;
  double x = engine.uniform(area.x_min, area.x_max), y = engine.uniform(area.y_min, area.y_max);
  double heading = engine.uniform(-std::numbers::pi, std::numbers::pi);
  double t = 0.0;
  auto emit = [&] {
    out.push_back({x, y, heading, t});
    t += dt;
  };
  while (out.size() < num_samples) {
    // Choose the next leg; turn in place towards it, emitting packets while turning.
    const double target = engine.uniform(-std::numbers::pi, std::numbers::pi);
    double remaining_leg = -c.mean_leg_m * std::log(1.0 - engine.uniform());
    double turn = wrap_angle(target - heading);
    while (std::abs(turn) > turn_step && out.size() < num_samples) {
      heading = wrap_angle(heading + std::copysign(turn_step, turn));
      turn = wrap_angle(target - heading);
      emit();
    }
    heading = target;
    while (remaining_leg > 0.0 && out.size() < num_samples) {
      double nx = x + step * std::cos(heading), ny = y + step * std::sin(heading);
      // Specular reflection at the border keeps the walk inside and its density uniform.
      if (nx < area.x_min || nx > area.x_max) {
        heading = wrap_angle(std::numbers::pi - heading);
        nx = std::clamp(2.0 * std::clamp(nx, area.x_min, area.x_max) - nx, area.x_min, area.x_max);
      }
      if (ny < area.y_min || ny > area.y_max) {
        heading = wrap_angle(-heading);
        ny = std::clamp(2.0 * std::clamp(ny, area.y_min, area.y_max) - ny, area.y_min, area.y_max);
      }
      x = nx;
      y = ny;
      remaining_leg -= step;
      emit();
    }
  }
  return out;
}

std::vector<pose> uniform_trajectory(const area_rect& area, std::size_t num_samples,
                                     const trajectory_config& c, rng& engine) {
  std::vector<pose> out;
  out.reserve(num_samples);
  const double dt = 1.0 / c.packet_rate_hz;
  for (std::size_t k = 0; k < num_samples; ++k) {
    const double x = engine.uniform(area.x_min, area.x_max);
    const double y = engine.uniform(area.y_min, area.y_max);
    const double heading = engine.uniform(-std::numbers::pi, std::numbers::pi);
    out.push_back({x, y, heading, static_cast<double>(k) * dt});
  }
  return out;
}

std::vector<pose> polyline_trajectory(std::span<const point2> waypoints, std::size_t num_samples,
                                      const trajectory_config& c) {
  CSIPOS_CHECK(waypoints.size() >= 2);
  std::vector<double> cumulative{0.0};
  for (std::size_t i = 1; i < waypoints.size(); ++i) {
    cumulative.push_back(cumulative.back() + std::hypot(waypoints[i].x - waypoints[i - 1].x,
                                                        waypoints[i].y - waypoints[i - 1].y));
  }
  const double total = cumulative.back();
  CSIPOS_CHECK(total > 0.0);
  std::vector<pose> out;
  out.reserve(num_samples);
  std::size_t leg = 1;
  for (std::size_t k = 0; k < num_samples; ++k) {
    // Arc length of sample k, evenly spaced and including both ends when n > 1.
    const double s = num_samples > 1 ? total * static_cast<double>(k) / (num_samples - 1) : 0.0;
    while (leg + 1 < cumulative.size() && cumulative[leg] < s) ++leg;
    const auto& a = waypoints[leg - 1];
    const auto& b = waypoints[leg];
    const double length = cumulative[leg] - cumulative[leg - 1];
    const double u = length > 0.0 ? std::clamp((s - cumulative[leg - 1]) / length, 0.0, 1.0) : 0.0;
    out.push_back({a.x + u * (b.x - a.x), a.y + u * (b.y - a.y), std::atan2(b.y - a.y, b.x - a.x),
                   s / c.speed_m_per_s});
  }
  return out;
}

std::vector<point2> vip_waypoints(const area_rect& area, double inset_m) {
  // Letters on a unit canvas [0, 3] x [0, 1], then scaled into the inset area. Pen-up moves run
  // along the bottom edge, as a robot would drive between letters.
  const std::vector<point2> unit = {
      {0.0, 1.0}, {0.4, 0.0}, {0.8, 1.0},              // V
      {0.8, 0.0}, {1.4, 0.0}, {1.4, 1.0}, {1.4, 0.0},  // across, then I up and down
      {2.0, 0.0}, {2.0, 1.0}, {2.8, 1.0}, {3.0, 0.85}, // P stem and bowl
      {3.0, 0.65}, {2.8, 0.5}, {2.0, 0.5}};
  const double x0 = area.x_min + inset_m, y0 = area.y_min + inset_m;
  const double w = area.width() - 2 * inset_m, h = area.depth() - 2 * inset_m;
  std::vector<point2> out;
  // Letters run along the longer side of the area.
  for (const auto& p : unit) {
    if (w >= h) {
      out.push_back({x0 + p.x / 3.0 * w, y0 + p.y * h});
    } else {
      out.push_back({x0 + (1.0 - p.y) * w, y0 + p.x / 3.0 * h});
    }
  }
  return out;
}

std::vector<point2> rectangle_waypoints(const area_rect& area, double inset_m) {
  const double x0 = area.x_min + inset_m, x1 = area.x_max - inset_m;
  const double y0 = area.y_min + inset_m, y1 = area.y_max - inset_m;
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}, {x0, y0}};
}

std::vector<std::size_t> random_holdout(std::size_t n, double fraction, rng& engine) {
  CSIPOS_CHECK(fraction >= 0.0 && fraction <= 1.0);
  std::vector<std::size_t> all(n);
  std::iota(all.begin(), all.end(), std::size_t{0});
  const auto k = static_cast<std::size_t>(std::llround(fraction * static_cast<double>(n)));
  // Partial Fisher-Yates with our own engine keeps the choice identical across platforms.
  for (std::size_t i = 0; i < k; ++i) std::swap(all[i], all[i + engine.uniform_index(n - i)]);
  all.resize(k);
  std::sort(all.begin(), all.end());
  return all;
}

}  // namespace csipos::sim
