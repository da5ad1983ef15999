// SPDX-License-Identifier: MIT
// Obstacles that attenuate the paths crossing them: flat panels (a TV, a cabinet, a partition)
// and vertical cylinders (people). A hard 0/1 shadow would make the channel jump when the UE
// moves by a millimetre; real shadows fade in over about a Fresnel-zone width because of
// diffraction around the edge, so the attenuation ramps in smoothly over `edge_width_m`.
#pragma once

#include "csipos/core/vec3.h"

#include <span>

namespace csipos::sim {

/// A rectangular panel: centre + s * axis_u + t * axis_v for |s| <= half_width_m,
/// |t| <= half_height_m (axis_u, axis_v orthonormal).
struct panel_blocker {
  vec3 centre_m;
  vec3 axis_u{0.0, 1.0, 0.0};
  vec3 axis_v{0.0, 0.0, 1.0};
  /// Half extents along axis_u and axis_v [m], > 0.
  double half_width_m = 0.5;
  double half_height_m = 0.3;
  /// Power attenuation of a path through the middle of the panel [dB], >= 0.
  double attenuation_db = 20.0;
  /// Width of the soft edge [m] over which attenuation ramps from 0 to full, > 0.
  double edge_width_m = 0.1;
};

/// A vertical cylinder from the floor up to height_m (a person's body).
struct cylinder_blocker {
  /// Centre of the footprint [m] (z ignored).
  vec3 base_m;
  double radius_m = 0.2;
  double height_m = 1.7;
  double attenuation_db = 12.0;
  double edge_width_m = 0.08;
};

/// Amplitude factor in (0, 1] of the segment a -> b passing the panel.
double transmission(const panel_blocker& panel, const vec3& a, const vec3& b);
/// Amplitude factor in (0, 1] of the segment a -> b passing the cylinder.
double transmission(const cylinder_blocker& cylinder, const vec3& a, const vec3& b);

/// Product of transmission factors of every blocker over every segment of the polyline
/// `points` (consecutive points are segments).
double transmission(std::span<const panel_blocker> panels,
                    std::span<const cylinder_blocker> cylinders, std::span<const vec3> points);

}  // namespace csipos::sim
