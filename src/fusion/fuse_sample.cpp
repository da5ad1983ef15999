// SPDX-License-Identifier: MIT
#include "csipos/fusion/fuse_sample.h"

#include "csipos/core/check.h"
#include "csipos/fusion/averaging.h"
#include "csipos/fusion/gaussian_conflation.h"

#include <algorithm>
#include <array>
#include <vector>

namespace csipos::fusion {

bool fuse_sample(const fuse_options& options, const grid::grid& g, std::span<const double> means,
                 std::span<const double> variances, std::span<const float> maps, const linear_fusion* nn,
                 std::span<double> x, std::span<double> variance, std::span<float> fused_map) {
  const auto d = static_cast<std::size_t>(g.num_dims);
  const std::size_t b_count = means.size() / d;
  switch (options.method) {
    case method::averaging:
      average_means(means, g.num_dims, x);
      // Spread of the averaged estimate if the maps' errors were independent: sum var / B'^2.
      for (std::size_t j = 0; j < d; ++j) {
        double s = 0.0;
        for (std::size_t b = 0; b < b_count; ++b) s += variances[b * d + j];
        variance[j] = s / static_cast<double>(b_count * b_count);
      }
      return false;
    case method::gaussian_conflation:
      gaussian_conflation(means, variances, g.num_dims, x, variance, options.variance_floor_m2);
      return false;
    case method::gaussian_conflation_full: {
      // The full covariance of each map, Eq. (covariancematrix), from the map itself.
      const std::size_t k = g.size();
      thread_local std::vector<double> covariances;
      covariances.resize(b_count * d * d);
      for (std::size_t b = 0; b < b_count; ++b) {
        grid::covariance(g, maps.subspan(b * k, k), std::span<double>(covariances.data() + b * d * d, d * d));
      }
      std::array<double, 9> cov{};
      gaussian_conflation_full(means, covariances, g.num_dims, x, std::span<double>(cov.data(), d * d),
                                       options.variance_floor_m2);
      for (std::size_t j = 0; j < d; ++j) variance[j] = cov[j * d + j];
      return false;
    }
    case method::probability_conflation: {
      const bool floored = conflate_maps(maps, b_count, options.conflation, fused_map).floored;
      grid::map_moments(g, fused_map, x, variance);
      return floored;
    }
    case method::nn_fusion:
      CSIPOS_CHECK(nn != nullptr);
      nn->apply(maps, x);
      std::fill(variance.begin(), variance.end(), 0.0);  // a linear layer gives no uncertainty
      return false;
  }
  return false;
}

bool reads_maps(method m) {
  return m == method::probability_conflation || m == method::gaussian_conflation_full || m == method::nn_fusion;
}

bool reads_variances(method m) { return m == method::averaging || m == method::gaussian_conflation; }

}  // namespace csipos::fusion
