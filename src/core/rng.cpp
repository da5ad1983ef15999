// SPDX-License-Identifier: MIT
#include "csipos/core/rng.h"

#include "csipos/core/units.h"

#include <cmath>

namespace csipos {

double rng::normal() {
  // 1 - u lies in (0, 1], so the logarithm is finite.
  const double u1 = 1.0 - uniform();
  const double u2 = uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(two_pi * u2);
}

cf64 rng::complex_normal(double variance) {
  const double u1 = 1.0 - uniform();
  const double u2 = uniform();
  const double radius = std::sqrt(-variance * std::log(u1));
  return std::polar(radius, two_pi * u2);
}

}  // namespace csipos
