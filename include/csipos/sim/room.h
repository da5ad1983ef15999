// SPDX-License-Identifier: MIT
// A rectangular room: the box [0, size.x] x [0, size.y] x [0, size.z] with one specular
// reflection coefficient per surface.
#pragma once

#include "csipos/core/vec3.h"

#include <array>
#include <string>

namespace csipos::sim {

/// Surfaces of the box, in the order of room::reflection.
enum class surface { x_min = 0, x_max = 1, y_min = 2, y_max = 3, floor = 4, ceiling = 5 };

/// How the surfaces reflect.
enum class reflection_model {
  /// room::reflection, whatever the angle of incidence.
  fixed,
  /// Fresnel coefficients of a dielectric half-space of room::permittivity, for vertically
  /// polarised antennas (the AP's and the UE's): a vertical E field is perpendicular to the
  /// plane of incidence at a wall (TE) and lies in it at the floor and ceiling (TM).
  fresnel,
};

/// "fixed", "fresnel".
const char* to_string(reflection_model m);
/// Inverse of to_string; throws csipos::error naming the valid names.
reflection_model reflection_model_from_string(const std::string& name);

/// Rectangular room.
struct room {
  /// Interior dimensions [m], each > 0.
  vec3 size_m{6.0, 7.0, 3.0};
  /// Amplitude reflection coefficient per surface (x_min, x_max, y_min, y_max, floor, ceiling),
  /// in [-1, 1]; negative values model the phase inversion of a reflection off a denser medium.
  std::array<double, 6> reflection{-0.5, -0.5, -0.5, -0.5, -0.55, -0.4};
  reflection_model model = reflection_model::fixed;
  /// Relative permittivity per surface (same order), >= 1, used by the fresnel model.
  std::array<double, 6> permittivity{5.24, 5.24, 5.24, 5.24, 5.24, 1.48};
};

/// Fresnel amplitude reflection coefficient of a half-space of relative permittivity `eps`
/// for incidence at cos_incidence = cos(angle from the normal), in [0, 1]:
///   TE (E perpendicular to the plane of incidence): (c - sqrt(eps - s^2)) / (c + sqrt(eps - s^2))
///   TM (E in it; sign of the vertical field, as in the two-ray ground model):
///       (eps c - sqrt(eps - s^2)) / (eps c + sqrt(eps - s^2)),  s^2 = 1 - c^2.
/// TE is negative, -1 at grazing; TM is +(sqrt(eps)-1)/(sqrt(eps)+1) at normal incidence, 0 at
/// the Brewster angle tan(theta) = sqrt(eps), -1 at grazing.
double fresnel_te(double eps, double cos_incidence);
double fresnel_tm(double eps, double cos_incidence);

/// Amplitude reflection coefficient of surface `s` at incidence cos_incidence.
double reflection_coefficient(const room& r, surface s, double cos_incidence);

/// True when p lies inside the room (boundary included).
bool contains(const room& r, const vec3& p);

}  // namespace csipos::sim
