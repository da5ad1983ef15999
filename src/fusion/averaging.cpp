// SPDX-License-Identifier: MIT
#include "csipos/fusion/averaging.h"

#include "csipos/core/check.h"

#include <algorithm>

namespace csipos::fusion {

void average_means(std::span<const double> means_bd, int num_dims, std::span<double> x_hat_d) {
  const auto d = static_cast<std::size_t>(num_dims);
  CSIPOS_CHECK(d >= 1 && x_hat_d.size() == d && !means_bd.empty() && means_bd.size() % d == 0);
  const std::size_t b = means_bd.size() / d;
  std::fill(x_hat_d.begin(), x_hat_d.end(), 0.0);
  for (std::size_t i = 0; i < b; ++i) {
    for (std::size_t j = 0; j < d; ++j) x_hat_d[j] += means_bd[i * d + j];
  }
  for (auto& v : x_hat_d) v /= static_cast<double>(b);
}

}  // namespace csipos::fusion
