// SPDX-License-Identifier: MIT
#include "csipos/grid/grid.h"
#include "csipos/grid/grid_fingerprint.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace csipos::grid {
namespace {

TEST(grid_fingerprint, is_fnv1a_over_the_dimensions_and_the_points) {
  // The value Python's FNV-1a gives for bytes([2]) + struct.pack('<4d', 0, 1, 2.5, -3).
  const std::vector<double> points{0.0, 1.0, 2.5, -3.0};
  EXPECT_EQ(grid_fingerprint(2, points), 0xa914e07d8688a754ull);
}

TEST(grid_fingerprint, tells_apart_grids_of_one_cell_count) {
  const auto a = make_regular_grid(std::vector<double>{0, 0}, std::vector<double>{4, 3}, std::vector<int>{22, 22});
  const auto b = make_regular_grid(std::vector<double>{0, 0}, std::vector<double>{4, 3}, std::vector<int>{22, 22});
  EXPECT_EQ(grid_fingerprint(a), grid_fingerprint(b));
  // Another room of the same K; one coordinate one ulp away; the same numbers read as 3-D.
  const auto other_room = make_regular_grid(std::vector<double>{0, 0}, std::vector<double>{5, 3}, std::vector<int>{22, 22});
  EXPECT_NE(grid_fingerprint(a), grid_fingerprint(other_room));
  auto moved = a.points;
  moved[101] = std::nextafter(moved[101], 10.0);
  EXPECT_NE(grid_fingerprint(a), grid_fingerprint(2, moved));
  EXPECT_NE(grid_fingerprint(2, std::span<const double>(a.points).first(12)), grid_fingerprint(3, std::span<const double>(a.points).first(12)));
  EXPECT_NE(grid_fingerprint(a), 0u);
}

}  // namespace
}  // namespace csipos::grid
