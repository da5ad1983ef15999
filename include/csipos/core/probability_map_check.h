// SPDX-License-Identifier: MIT
// Whether K floats are a probability map: the one rule a live report's maps and Python's map
// arguments (fuse, Grid.moments) are checked against.
#pragma once

#include <cstddef>
#include <span>

namespace csipos {

/// Within this of 1 a map's sum counts as 1 (float32 maps of 65,536 cells sum to 1 to ~1e-4).
inline constexpr double map_sum_tolerance = 1e-3;

struct map_problem {
  enum class kind { none, bad_entry, bad_sum } what = kind::none;
  /// bad_entry: the first cell that is NaN, infinite or negative.
  std::size_t cell = 0;
  /// bad_sum: the sum.
  double sum = 0.0;
};

/// The first way `p` is not a probability map: an entry not finite and >= 0, or a sum not 1
/// within map_sum_tolerance; kind::none when it is one.
map_problem probability_map_problem(std::span<const float> p);

}  // namespace csipos
