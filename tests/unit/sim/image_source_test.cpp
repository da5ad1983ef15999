// SPDX-License-Identifier: MIT
#include "csipos/core/rng.h"
#include "csipos/sim/image_source.h"

#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <map>

namespace csipos::sim {
namespace {

// Geometry is double precision throughout; 1e-9 m is far above round-off, far below any error.
constexpr double length_tolerance_m = 1e-9;

const room test_room{{4.0, 5.0, 2.8}, {-0.3, -0.4, -0.5, -0.6, -0.7, -0.8}};

vec3 random_point(rng& r) {
  return {r.uniform(0.1, 3.9), r.uniform(0.1, 4.9), r.uniform(0.1, 2.7)};
}

// Index of the surface a point lies on, or -1.
int surface_of(const vec3& p) {
  for (int a = 0; a < 3; ++a) {
    if (std::abs(p[a]) < 1e-9) return 2 * a;
    if (std::abs(p[a] - test_room.size_m[a]) < 1e-9) return 2 * a + 1;
  }
  return -1;
}

TEST(image_source, counts_per_order_match_the_box_lattice) {
  // Images of exact order k in a box: 1, 6, 18, 38 (the octahedral numbers 2k^2... sequence
  // 4k^2 + 2 for k >= 1).
  std::map<int, int> count;
  for (const auto& i : image_indices(test_room, 3)) ++count[i.order];
  EXPECT_EQ(count[0], 1);
  EXPECT_EQ(count[1], 6);
  EXPECT_EQ(count[2], 18);
  EXPECT_EQ(count[3], 38);
  EXPECT_EQ(image_indices(test_room, 3).front().order, 0);
}

TEST(image_source, first_order_image_is_the_mirrored_source) {
  const vec3 s{1.0, 2.0, 1.5};
  for (const auto& i : image_indices(test_room, 1)) {
    if (i.order != 1) continue;
    const vec3 img = image_position(test_room, i, s);
    // Exactly one coordinate changes, mirrored in a wall at 0 or L.
    int changed = 0;
    for (int a = 0; a < 3; ++a) {
      if (img[a] != s[a]) {
        ++changed;
        EXPECT_TRUE(std::abs(img[a] + s[a]) < 1e-12 ||
                    std::abs(img[a] - (2 * test_room.size_m[a] - s[a])) < 1e-12);
      }
    }
    EXPECT_EQ(changed, 1);
  }
}

TEST(image_source, path_through_reflection_points_has_the_image_distance) {
  rng r(5);
  for (int trial = 0; trial < 20; ++trial) {
    const vec3 s = random_point(r), x = random_point(r);
    for (const auto& i : image_indices(test_room, 3)) {
      const auto points = reflection_points(test_room, i, s, x);
      ASSERT_EQ(static_cast<int>(points.size()), i.order);
      double length = 0.0, gain = 1.0;
      vec3 previous = s;
      for (const auto& p : points) {
        // Every reflection point lies on a surface, inside the room.
        const int surf = surface_of(p);
        ASSERT_GE(surf, 0) << p.x << " " << p.y << " " << p.z;
        ASSERT_TRUE(contains(test_room, p));
        gain *= test_room.reflection[surf];
        length += distance(previous, p);
        previous = p;
      }
      length += distance(previous, x);
      EXPECT_NEAR(length, distance(image_position(test_room, i, s), x), length_tolerance_m);
      // The surfaces the path touches are exactly those whose coefficients make the gain.
      EXPECT_NEAR(gain, i.reflection_gain, 1e-12);
    }
  }
}

TEST(image_source, specular_reflection_has_equal_angles) {
  // Off the floor: the reflection point divides the horizontal distance in the ratio of heights.
  const vec3 s{1.0, 1.0, 1.0}, x{3.0, 1.0, 0.5};
  for (const auto& i : image_indices(test_room, 1)) {
    if (i.order != 1 || i.parity[2] != 1 || i.lattice[2] != 0) continue;
    const auto p = reflection_points(test_room, i, s, x);
    ASSERT_EQ(p.size(), 1u);
    EXPECT_NEAR(p[0].z, 0.0, 1e-12);
    EXPECT_NEAR((p[0].x - s.x) / (x.x - p[0].x), s.z / x.z, 1e-12);
  }
}

TEST(image_source, path_lengths_are_reciprocal) {
  // Reversing a path reverses its reflection sequence (lattice index m -> -m for even parity),
  // so the set of (length, gain) pairs is the same from either end.
  rng r(6);
  const vec3 a = random_point(r), b = random_point(r);
  std::vector<std::pair<double, double>> forward, backward;
  for (const auto& i : image_indices(test_room, 3)) {
    forward.emplace_back(distance(image_position(test_room, i, a), b), i.reflection_gain);
    backward.emplace_back(distance(image_position(test_room, i, b), a), i.reflection_gain);
  }
  std::sort(forward.begin(), forward.end());
  std::sort(backward.begin(), backward.end());
  ASSERT_EQ(forward.size(), backward.size());
  for (std::size_t k = 0; k < forward.size(); ++k) {
    EXPECT_NEAR(forward[k].first, backward[k].first, length_tolerance_m);
    EXPECT_NEAR(forward[k].second, backward[k].second, 1e-12);
  }
}

// Closed forms of the Fresnel coefficients (room.h).
constexpr double coefficient_tolerance = 1e-12;

TEST(fresnel, normal_incidence_gives_the_half_space_coefficient) {
  for (double eps : {1.48, 2.73, 5.24}) {
    const double expected = (1.0 - std::sqrt(eps)) / (1.0 + std::sqrt(eps));
    EXPECT_NEAR(fresnel_te(eps, 1.0), expected, coefficient_tolerance);
    // The TM sign convention follows the vertical field (two-ray ground model).
    EXPECT_NEAR(fresnel_tm(eps, 1.0), -expected, coefficient_tolerance);
  }
}

TEST(fresnel, tm_vanishes_at_the_brewster_angle_and_both_invert_at_grazing) {
  for (double eps : {2.73, 5.24}) {
    const double cos_brewster = 1.0 / std::sqrt(1.0 + eps);  // tan(theta_B) = sqrt(eps)
    EXPECT_NEAR(fresnel_tm(eps, cos_brewster), 0.0, coefficient_tolerance);
    EXPECT_NEAR(fresnel_te(eps, 0.0), -1.0, coefficient_tolerance);
    EXPECT_NEAR(fresnel_tm(eps, 0.0), -1.0, coefficient_tolerance);
    EXPECT_LT(fresnel_te(eps, 0.5), 0.0);
  }
  // No contrast, no reflection.
  EXPECT_NEAR(fresnel_te(1.0, 0.3), 0.0, coefficient_tolerance);
  EXPECT_NEAR(fresnel_tm(1.0, 0.3), 0.0, coefficient_tolerance);
}

TEST(fresnel, path_gain_uses_the_incidence_of_the_unfolded_line) {
  room r = test_room;
  const auto indices = image_indices(r, 2);
  const vec3 source{1.0, 2.0, 0.5}, receiver{3.0, 3.5, 1.5};
  // Fixed model: the precomputed product.
  for (const auto& index : indices) {
    EXPECT_EQ(reflection_gain(r, index, receiver - image_position(r, index, source)), index.reflection_gain);
  }
  r.model = reflection_model::fresnel;
  r.permittivity = {2.0, 3.0, 4.0, 5.0, 6.0, 7.0};
  for (const auto& index : indices) {
    if (index.order != 1) continue;
    const vec3 u = receiver - image_position(r, index, source);
    for (int a = 0; a < 3; ++a) {
      if (index.parity[a] == 0 && index.lattice[a] == 0) continue;
      // The one reflecting surface: the low one for m = 0, the high one for m = 1.
      const int surface_index = 2 * a + (index.lattice[a] == 0 ? 0 : 1);
      const double c = std::abs(u[a]) / norm(u);
      const double expected = a == 2 ? fresnel_tm(r.permittivity[surface_index], c)
                                     : fresnel_te(r.permittivity[surface_index], c);
      EXPECT_NEAR(reflection_gain(r, index, u), expected, coefficient_tolerance) << "axis " << a;
      // ... which equals the incidence at the reflection point itself.
      const auto points = reflection_points(r, index, source, receiver);
      ASSERT_EQ(points.size(), 1u);
      const vec3 in = points[0] - source;
      EXPECT_NEAR(std::abs(in[a]) / norm(in), c, 1e-12);
    }
  }
}

}  // namespace
}  // namespace csipos::sim
