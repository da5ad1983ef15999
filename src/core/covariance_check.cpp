// SPDX-License-Identifier: MIT
#include "csipos/core/covariance_check.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace csipos {

bool symmetric(std::span<const double> c, int d, double slack_m2) {
  const auto n = static_cast<std::size_t>(d);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      const double tol = 1e-9 * (std::abs(c[i * n + i]) + std::abs(c[j * n + j])) + slack_m2 + 1e-300;
      if (!(std::abs(c[i * n + j] - c[j * n + i]) <= tol)) return false;
    }
  }
  return true;
}

double moment_rounding_m2(std::span<const double> mean_m) {
  double scale = 1.0;
  for (const double v : mean_m) scale += v * v;
  return 1e-6 * scale;
}

bool positive_semidefinite(std::span<const double> c, int d, double slack_m2) {
  if (d < 1 || d > 3 || c.size() != static_cast<std::size_t>(d * d) || !(slack_m2 >= 0.0)) return false;
  if (!std::all_of(c.begin(), c.end(), [](double v) { return std::isfinite(v); })) return false;
  double trace = 0.0;
  for (int i = 0; i < d; ++i) {
    const double v = c[static_cast<std::size_t>(i * d + i)];
    if (!(v >= -slack_m2)) return false;
    trace += std::max(v, 0.0);
  }
  if (trace == 0.0 && slack_m2 == 0.0) return std::all_of(c.begin(), c.end(), [](double v) { return v == 0.0; });
  const double eps = slack_m2 + 1e-9 * trace;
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
