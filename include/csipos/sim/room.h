// SPDX-License-Identifier: MIT
// A rectangular room: the box [0, size.x] x [0, size.y] x [0, size.z] with one specular
// reflection coefficient per surface.
#pragma once

#include "csipos/sim/geometry.h"

#include <array>

namespace csipos::sim {

/// Surfaces of the box, in the order of room::reflection.
enum class surface { x_min = 0, x_max = 1, y_min = 2, y_max = 3, floor = 4, ceiling = 5 };

/// Rectangular room.
struct room {
  /// Interior dimensions [m], each > 0.
  vec3 size_m{6.0, 7.0, 3.0};
  /// Amplitude reflection coefficient per surface (x_min, x_max, y_min, y_max, floor, ceiling),
  /// in [-1, 1]; negative values model the phase inversion of a reflection off a denser medium.
  std::array<double, 6> reflection{-0.5, -0.5, -0.5, -0.5, -0.55, -0.4};
};

/// True when p lies inside the room (boundary included).
bool contains(const room& r, const vec3& p);

}  // namespace csipos::sim
