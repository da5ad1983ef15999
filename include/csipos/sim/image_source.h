// SPDX-License-Identifier: MIT
// Specular reflections in a rectangular room by the image-source method (Allen & Berkley 1979).
// In a box every image source is valid (the room is convex), so images form a lattice: along
// axis a, the image of coordinate s is (1 - 2 p) s + 2 m L with p in {0, 1}, m in Z; it has
// |m - p| reflections off the surface at 0 and |m| off the surface at L.
#pragma once

#include "csipos/core/vec3.h"
#include "csipos/sim/room.h"

#include <array>
#include <vector>

namespace csipos::sim {

/// One reflection sequence, independent of where the source is.
struct image_index {
  /// Per axis: parity p (0 or 1) and lattice index m.
  std::array<int, 3> parity{};
  std::array<int, 3> lattice{};
  /// Number of reflections (the path's order); 0 is the direct path.
  int order = 0;
  /// Product of the reflection coefficients met along the path.
  double reflection_gain = 1.0;
};

/// All reflection sequences of order <= max_order, direct path first, then by order.
std::vector<image_index> image_indices(const room& r, int max_order);

/// Product of the reflection coefficients of the path `index` whose unfolded straight line
/// (from the image of the source to the receiver) runs along `unfolded_direction`: every
/// reflection off a surface normal to axis a meets it at cos(incidence) = |u_a| / |u|. Equals
/// index.reflection_gain for the fixed reflection model.
double reflection_gain(const room& r, const image_index& index, const vec3& unfolded_direction);

/// Position of the image of `source` under reflection sequence `index`.
vec3 image_position(const room& r, const image_index& index, const vec3& source);

/// The specular path from `source` to `receiver` for `index`, as the points where it touches a
/// surface, in travel order (source and receiver excluded; empty for the direct path). Found by
/// unfolding: the straight line from the image to the receiver crosses the lattice planes at the
/// reflection points, which fold back into the room.
std::vector<vec3> reflection_points(const room& r, const image_index& index, const vec3& source,
                                    const vec3& receiver);
/// The same points appended to `out` (no allocation once `out` has capacity: the hot path).
void append_reflection_points(const room& r, const image_index& index, const vec3& source,
                              const vec3& receiver, std::vector<vec3>& out);

}  // namespace csipos::sim
