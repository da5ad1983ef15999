// SPDX-License-Identifier: MIT
#include "csipos/core/probability_map_check.h"

#include <cmath>

namespace csipos {

map_problem probability_map_problem(std::span<const float> p) {
  double sum = 0.0;
  for (std::size_t c = 0; c < p.size(); ++c) {
    if (!(p[c] >= 0.0f) || !std::isfinite(p[c])) return {.what = map_problem::kind::bad_entry, .cell = c, .sum = 0.0};
    sum += p[c];
  }
  if (std::abs(sum - 1.0) > map_sum_tolerance) return {.what = map_problem::kind::bad_sum, .cell = 0, .sum = sum};
  return {};
}

}  // namespace csipos
