// SPDX-License-Identifier: MIT
#include "csipos/fusion/fuse.h"

#include "csipos/core/check.h"
#include "csipos/core/error.h"
#include "csipos/fusion/averaging.h"

#include <algorithm>
#include <vector>

namespace csipos::fusion {

namespace {

// The estimates' maps as one row-major [B', K] block, the layout the conflation and the linear
// layer read: in place when they already lie one after the other (the locator and the
// prediction files keep them so), else gathered into `scratch`.
std::span<const float> stacked_maps(std::span<const estimate> in, std::size_t k, std::vector<float>& scratch) {
  bool adjacent = true;
  for (std::size_t b = 0; b < in.size(); ++b) {
    if (in[b].map.size() != k) raise("fusion: estimate {} has a map of {} points, the grid {}", b, in[b].map.size(), k);
    adjacent = adjacent && in[b].map.data() == in[0].map.data() + b * k;
  }
  if (adjacent) return {in[0].map.data(), in.size() * k};
  scratch.resize(in.size() * k);
  for (std::size_t b = 0; b < in.size(); ++b) std::copy(in[b].map.begin(), in[b].map.end(), scratch.begin() + static_cast<std::ptrdiff_t>(b * k));
  return scratch;
}

void set_diagonal(std::span<const double> variance_d, std::size_t d, fused_estimate& out) {
  for (std::size_t j = 0; j < d; ++j) out.covariance[j * d + j] = variance_d[j];
}

}  // namespace

fused_estimate fuse(method rule, std::span<const estimate> in, const fuse_context& context, std::span<float> fused_map) {
  const auto d = static_cast<std::size_t>(context.num_dims);
  CSIPOS_CHECK(d == 2 || d == 3);
  if (in.empty()) raise("fusion: no estimates to fuse");
  const std::size_t b_count = in.size();
  fused_estimate out;
  out.rule = rule;
  const std::span<double> x(out.position.data(), d);
  // The moments as the per-axis kernels read them: means [B', D], variances [B', D].
  thread_local std::vector<double> means, variances, covariances;
  thread_local std::vector<float> maps_scratch, map_scratch;
  means.resize(b_count * d);
  variances.resize(b_count * d);
  for (std::size_t b = 0; b < b_count; ++b) {
    for (std::size_t j = 0; j < d; ++j) {
      means[b * d + j] = in[b].mean[j];
      variances[b * d + j] = in[b].covariance[j * d + j];
    }
  }
  std::array<double, 3> variance{};
  const std::span<double> var(variance.data(), d);
  switch (rule) {
    case method::averaging:
      average_means(means, context.num_dims, x);
      // Spread of the averaged estimate if the maps' errors were independent: sum var / B'^2.
      for (std::size_t j = 0; j < d; ++j) {
        for (std::size_t b = 0; b < b_count; ++b) variance[j] += variances[b * d + j];
        variance[j] /= static_cast<double>(b_count * b_count);
      }
      set_diagonal(var, d, out);
      break;
    case method::gaussian_conflation:
      gaussian_conflation(means, variances, context.num_dims, x, var, context.variance_floor_m2);
      set_diagonal(var, d, out);
      break;
    case method::gaussian_conflation_full: {
      covariances.resize(b_count * d * d);
      for (std::size_t b = 0; b < b_count; ++b) {
        const std::span<double> c(covariances.data() + b * d * d, d * d);
        if (in[b].full_covariance) {
          std::copy_n(in[b].covariance.begin(), d * d, c.begin());
          continue;
        }
        // The full covariance of the map itself, Eq. (covariancematrix).
        if (context.grid == nullptr) raise("fusion: {} needs each estimate's full covariance, or its map and the grid", paper_label(rule));
        if (in[b].map.size() != context.grid->size()) {
          raise("fusion: {} computes estimate {}'s covariance from its map: {} points, the grid has {}", paper_label(rule), b,
                in[b].map.size(), context.grid->size());
        }
        grid::covariance(*context.grid, in[b].map, c);
        for (double& v : c) v *= in[b].map_covariance_scale;
      }
      gaussian_conflation_full(means, covariances, context.num_dims, x, std::span<double>(out.covariance.data(), d * d),
                               context.variance_floor_m2);
      break;
    }
    case method::probability_conflation: {
      if (context.grid == nullptr) raise("fusion: {} needs the maps' grid", paper_label(rule));
      const std::size_t k = context.grid->size();
      const auto maps = stacked_maps(in, k, maps_scratch);
      if (fused_map.empty()) {
        map_scratch.resize(k);
        fused_map = map_scratch;
      }
      CSIPOS_CHECK(fused_map.size() == k);
      out.floored = conflate_maps(maps, b_count, context.conflation, fused_map).floored;
      grid::map_moments(*context.grid, fused_map, x, var);
      set_diagonal(var, d, out);
      break;
    }
    case method::nn_fusion: {
      if (context.nn == nullptr) raise("fusion: {} needs its trained layer", paper_label(rule));
      const auto& nn = *context.nn;
      if (nn.num_maps() != b_count || static_cast<std::size_t>(nn.num_dims()) != d) {
        raise("fusion: the NN fusion layer fuses {} maps in {}-D; got {} estimates in {}-D", nn.num_maps(), nn.num_dims(), b_count, d);
      }
      nn.apply(stacked_maps(in, nn.num_grid_points(), maps_scratch), x);
      if (!context.nn_covariance.empty()) {
        CSIPOS_CHECK(context.nn_covariance.size() == d * d);
        std::copy(context.nn_covariance.begin(), context.nn_covariance.end(), out.covariance.begin());
      }
      break;
    }
  }
  return out;
}

void diagonal(const fused_estimate& f, int num_dims, std::span<double> variance_d) {
  const auto d = static_cast<std::size_t>(num_dims);
  CSIPOS_CHECK(variance_d.size() == d);
  for (std::size_t j = 0; j < d; ++j) variance_d[j] = f.covariance[j * d + j];
}

}  // namespace csipos::fusion
