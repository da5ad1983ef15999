// SPDX-License-Identifier: MIT
#include "csipos/core/covariance_check.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace csipos {

bool symmetric(std::span<const double> c, int d) {
  const auto n = static_cast<std::size_t>(d);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      const double tol = 1e-9 * (std::abs(c[i * n + i]) + std::abs(c[j * n + j])) + 1e-300;
      if (!(std::abs(c[i * n + j] - c[j * n + i]) <= tol)) return false;
    }
  }
  return true;
}

bool positive_semidefinite(std::span<const double> c, int d) {
  if (d < 1 || d > 3 || c.size() != static_cast<std::size_t>(d * d)) return false;
  double trace = 0.0;
  for (int i = 0; i < d; ++i) {
    const double v = c[static_cast<std::size_t>(i * d + i)];
    if (!(v >= 0.0) || !std::isfinite(v)) return false;
    trace += v;
  }
  if (!std::all_of(c.begin(), c.end(), [](double v) { return std::isfinite(v); })) return false;
  if (trace == 0.0) return std::all_of(c.begin(), c.end(), [](double v) { return v == 0.0; });
  const double eps = 1e-9 * trace;
  double l[3][3] = {};
  for (int i = 0; i < d; ++i) {
    for (int j = 0; j <= i; ++j) {
      double s = c[static_cast<std::size_t>(i * d + j)] + (i == j ? eps : 0.0);
      for (int k = 0; k < j; ++k) s -= l[i][k] * l[j][k];
      if (i == j) {
        if (!(s > 0.0)) return false;
        l[i][i] = std::sqrt(s);
      } else {
        l[i][j] = s / l[j][j];
      }
    }
  }
  return true;
}

}  // namespace csipos
