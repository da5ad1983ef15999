// SPDX-License-Identifier: MIT
// Grid points g_k in R^D, k = 1..K (the matrix G of section III-C): regular K_x x K_y (x K_z)
// grids spanning a target area, or irregular point sets such as a fingerprint survey's
// reference points.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace csipos::grid {

/// A set of grid points.
struct grid {
  /// Spatial dimensions D: 2 or 3.
  int num_dims = 2;
  /// Points [K, D] row-major, metres.
  std::vector<double> points;
  /// Regular grids only: points per axis {K_x, K_y[, K_z]}, the first point and the spacing per
  /// axis [m]. Point (i_x, i_y[, i_z]) has index ((i_x * K_y) + i_y) [* K_z + i_z] (row-major).
  std::vector<int> shape;
  std::vector<double> origin_m, spacing_m;

  std::size_t size() const { return points.size() / static_cast<std::size_t>(num_dims); }
  bool is_regular() const { return !shape.empty(); }
  std::span<const double> point(std::size_t k) const {
    return {points.data() + k * static_cast<std::size_t>(num_dims), static_cast<std::size_t>(num_dims)};
  }
};

/// A regular grid whose corner points sit on the corners of the box [min_m, max_m]: counts[d]
/// points along axis d (>= 2 each), so its convex hull is exactly the box.
grid make_regular_grid(std::span<const double> min_m, std::span<const double> max_m,
                       std::span<const int> counts);

/// A regular grid over the bounding box of `positions` [N, D], grown by `margin_m` per side.
grid regular_grid_over(std::span<const double> positions, int num_dims, std::span<const int> counts,
                       double margin_m);

/// An irregular grid from points [K, D]. Throws csipos::error if there are fewer than D + 1
/// points, duplicates, non-finite values, or all points lie on a line (plane for D = 3).
grid make_irregular_grid(std::vector<double> points, int num_dims);

/// Expected location x_hat = G p [D], Eq. (expectedlocation).
void expected_location(const grid& g, std::span<const float> pmf, std::span<double> x_hat);

/// Covariance C = sum_k p_k (g_k - x_hat)(g_k - x_hat)^T [D, D], Eq. (covariancematrix).
void covariance(const grid& g, std::span<const float> pmf, std::span<double> cov);

/// Both in one pass for the mean: x_hat [D] and C [D, D].
void mean_and_covariance(const grid& g, std::span<const float> pmf, std::span<double> x_hat, std::span<double> cov);

/// A map's mean x_hat [D] and per-axis variance (the diagonal of C) [D]: what a prediction file
/// stores for every map, Eqs. (expectedlocation, covariancematrix).
void map_moments(const grid& g, std::span<const float> pmf, std::span<double> x_hat, std::span<double> variance);

}  // namespace csipos::grid
