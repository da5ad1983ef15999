// SPDX-License-Identifier: MIT
// Gaussian conflation, Eq. (Gaussianconflation) with Hill's Thm. 6.1: B' estimates mu_b with
// per-axis error variances sigma2_{b,d} (from each map's covariance, Eq. (covariancematrix));
//   x_hat_d = sum_b mu_{b,d} / sigma2_{b,d}  /  sum_b 1 / sigma2_{b,d},
//   fused variance_d = 1 / sum_b 1 / sigma2_{b,d}
// (the paper prints the fused variance without the outer inverse: a typo; the inverse-variance
// weighted mean of independent Gaussians has exactly this variance). Only 2 D B' reals travel
// to the central processor.
#pragma once

#include "csipos/core/units.h"

#include <span>

namespace csipos::fusion {

/// Variances below `variance_floor_m2` are raised to it: a map concentrated on one grid point
/// has zero variance, which would give it all the weight (and 1/0). The default, (1 mm)^2, is
/// far below any map's real uncertainty, so it only guards the degenerate case.
inline constexpr double default_variance_floor_m2 = min_variance_m2;

/// x_hat [D] and its variance [D] from means [B', D] and variances [B', D] (row-major, m, m^2).
void gaussian_conflation(std::span<const double> means_bd, std::span<const double> variances_bd,
                         int num_dims, std::span<double> x_hat_d, std::span<double> variance_d,
                         double variance_floor_m2 = default_variance_floor_m2);

/// Full-covariance Gaussian conflation (beyond the paper): the normalised product of the B'
/// Gaussians N(mu_b, C_b), with C_b each map's covariance matrix (Eq. covariancematrix):
///   C = (sum_b C_b^-1)^-1,   x_hat = C sum_b C_b^-1 mu_b.
/// Unlike the per-axis form it keeps each map's correlation between the axes, so a map that is a
/// ridge along its AP's bearing (sure of the angle, unsure of the range) constrains only across
/// the ridge; two APs' ridges then cross at the position. D + D(D+1)/2 reals per map (5 in 2-D).
/// Each C_b is regularised to C_b + floor * I: a map on one grid point has C_b = 0 and a map on a
/// line of points a singular C_b. With diagonal C_b it equals gaussian_conflation up to the
/// floor (added here, a lower bound there).
/// Means [B', D], covariances [B', D, D] (row-major, m, m^2) -> x_hat [D], covariance [D, D].
void gaussian_conflation_full(std::span<const double> means_bd, std::span<const double> covariances_bdd,
                              int num_dims, std::span<double> x_hat_d, std::span<double> covariance_dd,
                              double variance_floor_m2 = default_variance_floor_m2);

}  // namespace csipos::fusion
