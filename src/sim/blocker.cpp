// SPDX-License-Identifier: MIT
#include "csipos/sim/blocker.h"

#include "csipos/core/units.h"

#include <algorithm>
#include <cmath>

namespace csipos::sim {
namespace {

// 0 -> 1 smoothstep; depth_m is how far inside the edge the crossing lies.
double ramp(double depth_m, double width_m) {
  const double u = std::clamp(depth_m / width_m + 0.5, 0.0, 1.0);
  return u * u * (3.0 - 2.0 * u);
}

double blocked_amplitude(double depth_m, double width_m, double attenuation_db) {
  const double r = ramp(depth_m, width_m);
  if (r == 0.0) return 1.0;  // clear of the obstacle; skips the pow in the common case
  return 1.0 - (1.0 - db_to_amplitude(-attenuation_db)) * r;
}

}  // namespace

double transmission(const panel_blocker& panel, const vec3& a, const vec3& b) {
  const vec3 normal = cross(panel.axis_u, panel.axis_v);
  const double da = dot(a - panel.centre_m, normal), db = dot(b - panel.centre_m, normal);
  if ((da > 0.0) == (db > 0.0) || da == db) return 1.0;  // both on one side: no crossing
  const double t = da / (da - db);
  const vec3 hit = a + (b - a) * t - panel.centre_m;
  const double s = std::abs(dot(hit, panel.axis_u)), v = std::abs(dot(hit, panel.axis_v));
  // Depth inside the rectangle: distance to the nearest edge (negative outside).
  const double depth = std::min(panel.half_width_m - s, panel.half_height_m - v);
  return blocked_amplitude(depth, panel.edge_width_m, panel.attenuation_db);
}

double transmission(const cylinder_blocker& c, const vec3& a, const vec3& b) {
  // Closest approach of the segment's horizontal projection to the cylinder axis.
  const double dx = b.x - a.x, dy = b.y - a.y;
  const double len2 = dx * dx + dy * dy;
  double t = 0.0;
  if (len2 > 0.0) t = std::clamp(((c.base_m.x - a.x) * dx + (c.base_m.y - a.y) * dy) / len2, 0.0, 1.0);
  const vec3 p = a + (b - a) * t;
  const double hx = p.x - c.base_m.x, hy = p.y - c.base_m.y;
  const double horizontal = std::sqrt(hx * hx + hy * hy);
  // Above the head, nothing is blocked; the top edge is soft like the sides.
  const double depth = std::min(c.radius_m - horizontal, c.height_m - p.z);
  return blocked_amplitude(depth, c.edge_width_m, c.attenuation_db);
}

double transmission(std::span<const panel_blocker> panels,
                    std::span<const cylinder_blocker> cylinders, std::span<const vec3> points) {
  double factor = 1.0;
  for (std::size_t i = 0; i + 1 < points.size(); ++i) {
    for (const auto& p : panels) factor *= transmission(p, points[i], points[i + 1]);
    for (const auto& c : cylinders) factor *= transmission(c, points[i], points[i + 1]);
  }
  return factor;
}

}  // namespace csipos::sim
