// SPDX-License-Identifier: MIT
// 3-D points and vectors [m]: the simulator's room geometry and the grid's simplices.
#pragma once

#include <cmath>

namespace csipos {

/// A point or vector in the room frame [m]: x, y horizontal, z up.
struct vec3 {
  double x = 0.0, y = 0.0, z = 0.0;

  constexpr vec3 operator+(const vec3& o) const { return {x + o.x, y + o.y, z + o.z}; }
  constexpr vec3 operator-(const vec3& o) const { return {x - o.x, y - o.y, z - o.z}; }
  constexpr vec3 operator*(double s) const { return {x * s, y * s, z * s}; }
  constexpr bool operator==(const vec3&) const = default;
  constexpr double& operator[](int axis) { return axis == 0 ? x : (axis == 1 ? y : z); }
  constexpr double operator[](int axis) const { return axis == 0 ? x : (axis == 1 ? y : z); }
};

constexpr double dot(const vec3& a, const vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
constexpr vec3 cross(const vec3& a, const vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double norm(const vec3& a) { return std::sqrt(dot(a, a)); }
inline double distance(const vec3& a, const vec3& b) { return norm(a - b); }

}  // namespace csipos
