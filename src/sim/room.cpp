// SPDX-License-Identifier: MIT
#include "csipos/sim/room.h"

#include "csipos/core/error.h"

#include <algorithm>
#include <cmath>

namespace csipos::sim {

bool contains(const room& r, const vec3& p) {
  for (int a = 0; a < 3; ++a) {
    if (p[a] < 0.0 || p[a] > r.size_m[a]) return false;
  }
  return true;
}

const char* to_string(reflection_model m) { return m == reflection_model::fresnel ? "fresnel" : "fixed"; }

reflection_model reflection_model_from_string(const std::string& name) {
  if (name == "fixed") return reflection_model::fixed;
  if (name == "fresnel") return reflection_model::fresnel;
  raise("unknown reflection model '{}'; must be fixed or fresnel", name);
}

// Both coefficients tend to -1 at grazing incidence; eps = 1 and c = 0 together would be 0 / 0.
double fresnel_te(double eps, double c) {
  const double root = std::sqrt(std::max(eps - (1.0 - c * c), 0.0));
  return c + root > 0.0 ? (c - root) / (c + root) : -1.0;
}

double fresnel_tm(double eps, double c) {
  const double root = std::sqrt(std::max(eps - (1.0 - c * c), 0.0));
  return eps * c + root > 0.0 ? (eps * c - root) / (eps * c + root) : -1.0;
}

double reflection_coefficient(const room& r, surface s, double cos_incidence) {
  const auto i = static_cast<std::size_t>(s);
  if (r.model == reflection_model::fixed) return r.reflection[i];
  const double c = std::clamp(cos_incidence, 0.0, 1.0);
  const bool horizontal_surface = s == surface::floor || s == surface::ceiling;
  return horizontal_surface ? fresnel_tm(r.permittivity[i], c) : fresnel_te(r.permittivity[i], c);
}

}  // namespace csipos::sim
