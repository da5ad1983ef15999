// SPDX-License-Identifier: MIT
#include "csipos/fusion/gaussian_conflation.h"

#include "csipos/core/check.h"

#include <algorithm>

namespace csipos::fusion {

void gaussian_conflation(std::span<const double> means_bd, std::span<const double> variances_bd,
                         int num_dims, std::span<double> x_hat_d, std::span<double> variance_d,
                         double variance_floor_m2) {
  const auto d = static_cast<std::size_t>(num_dims);
  CSIPOS_CHECK(d >= 1 && !means_bd.empty() && means_bd.size() % d == 0);
  CSIPOS_CHECK(variances_bd.size() == means_bd.size() && x_hat_d.size() == d && variance_d.size() == d);
  CSIPOS_CHECK(variance_floor_m2 > 0.0);
  const std::size_t b = means_bd.size() / d;
  for (std::size_t j = 0; j < d; ++j) {
    double weighted = 0.0, precision = 0.0;
    for (std::size_t i = 0; i < b; ++i) {
      const double w = 1.0 / std::max(variances_bd[i * d + j], variance_floor_m2);
      weighted += w * means_bd[i * d + j];
      precision += w;
    }
    x_hat_d[j] = weighted / precision;
    variance_d[j] = 1.0 / precision;
  }
}

}  // namespace csipos::fusion
