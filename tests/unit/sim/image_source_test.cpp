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

}  // namespace
}  // namespace csipos::sim
