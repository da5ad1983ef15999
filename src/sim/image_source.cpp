// SPDX-License-Identifier: MIT
#include "csipos/sim/image_source.h"

#include "csipos/core/check.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace csipos::sim {
namespace {

// Reflections on the low and high surface of one axis for (p, m).
int low_hits(int p, int m) { return std::abs(m - p); }
int high_hits(int m) { return std::abs(m); }

// Folds an unfolded coordinate back into [0, length]: a triangle wave of period 2 * length.
double fold(double u, double length) {
  const double period = 2.0 * length;
  double v = std::fmod(u, period);
  if (v < 0.0) v += period;
  return v <= length ? v : period - v;
}

}  // namespace

std::vector<image_index> image_indices(const room& r, int max_order) {
  CSIPOS_CHECK(max_order >= 0 && max_order <= 12, "max_order = {}", max_order);
  std::vector<image_index> out;
  const int m_max = max_order;  // |m| <= order is necessary for order <= max_order
  for (int px = 0; px <= 1; ++px)
    for (int py = 0; py <= 1; ++py)
      for (int pz = 0; pz <= 1; ++pz)
        for (int mx = -m_max; mx <= m_max; ++mx)
          for (int my = -m_max; my <= m_max; ++my)
            for (int mz = -m_max; mz <= m_max; ++mz) {
              const std::array<int, 3> p{px, py, pz}, m{mx, my, mz};
              int order = 0;
              double gain = 1.0;
              for (int a = 0; a < 3; ++a) {
                const int lo = low_hits(p[a], m[a]), hi = high_hits(m[a]);
                order += lo + hi;
                gain *= std::pow(r.reflection[2 * a], lo) * std::pow(r.reflection[2 * a + 1], hi);
              }
              if (order <= max_order) out.push_back(image_index{p, m, order, gain});
            }
  std::stable_sort(out.begin(), out.end(), [](const image_index& a, const image_index& b) {
    return a.order < b.order;
  });
  return out;
}

double reflection_gain(const room& r, const image_index& index, const vec3& unfolded_direction) {
  if (r.model == reflection_model::fixed || index.order == 0) return index.reflection_gain;
  const double length = norm(unfolded_direction);
  double gain = 1.0;
  for (int a = 0; a < 3; ++a) {
    const int lo = low_hits(index.parity[a], index.lattice[a]), hi = high_hits(index.lattice[a]);
    if (lo + hi == 0) continue;
    const double c = std::abs(unfolded_direction[a]) / length;
    gain *= std::pow(reflection_coefficient(r, static_cast<surface>(2 * a), c), lo) *
            std::pow(reflection_coefficient(r, static_cast<surface>(2 * a + 1), c), hi);
  }
  return gain;
}

vec3 image_position(const room& r, const image_index& index, const vec3& source) {
  vec3 image;
  for (int a = 0; a < 3; ++a) {
    const double sign = index.parity[a] == 0 ? 1.0 : -1.0;
    image[a] = sign * source[a] + 2.0 * index.lattice[a] * r.size_m[a];
  }
  return image;
}

void append_reflection_points(const room& r, const image_index& index, const vec3& source,
                              const vec3& receiver, std::vector<vec3>& out) {
  const vec3 image = image_position(r, index, source);
  // Parameters t in (0, 1) along image -> receiver where the line crosses a plane u = k * L;
  // there are exactly `order` of them (order <= 12), so a fixed array holds them.
  std::array<double, 16> crossings{};
  std::size_t count = 0;
  for (int a = 0; a < 3; ++a) {
    const double u0 = image[a], u1 = receiver[a], length = r.size_m[a];
    if (u0 == u1) continue;
    const double k_lo = std::ceil(std::min(u0, u1) / length);
    const double k_hi = std::floor(std::max(u0, u1) / length);
    for (double k = k_lo; k <= k_hi; ++k) {
      const double t = (k * length - u0) / (u1 - u0);
      if (t > 1e-12 && t < 1.0 - 1e-12) {
        CSIPOS_CHECK(count < crossings.size(), "more crossings than any order allows");
        crossings[count++] = t;
      }
    }
  }
  std::sort(crossings.begin(), crossings.begin() + static_cast<std::ptrdiff_t>(count));
  for (std::size_t i = 0; i < count; ++i) {
    const vec3 unfolded = image + (receiver - image) * crossings[i];
    out.push_back({fold(unfolded.x, r.size_m.x), fold(unfolded.y, r.size_m.y),
                   fold(unfolded.z, r.size_m.z)});
  }
}

std::vector<vec3> reflection_points(const room& r, const image_index& index, const vec3& source,
                                    const vec3& receiver) {
  std::vector<vec3> points;
  append_reflection_points(r, index, source, receiver, points);
  return points;
}

}  // namespace csipos::sim
