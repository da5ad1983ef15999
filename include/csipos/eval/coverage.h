// SPDX-License-Identifier: MIT
// Whether the covariances that come with the estimates describe their errors: the share of true
// positions inside the nominal 50 / 90 / 95 % ellipses (squared Mahalanobis distance against the
// chi-square quantile of the dimension), the mean log-likelihood of the truth under the Gaussian
// N(estimate, covariance), and the sharpness (the median area of the 95 % ellipse, or volume in
// 3-D). A covariance that describes its errors covers each nominal share of the positions.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <span>
#include <vector>

namespace csipos::eval {

/// The nominal coverages reported, in this order.
inline constexpr std::array<double, 3> nominal_coverages{0.50, 0.90, 0.95};

struct coverage_summary {
  std::size_t n = 0;
  /// Observed share of truths inside each nominal ellipse (nominal_coverages order).
  std::array<double, 3> covered{};
  /// Mean of log N(truth; estimate, covariance) [nats]; higher is better.
  double mean_log_likelihood = 0.0;
  /// Median area [m^2] (2-D) or volume [m^3] (3-D) of the 95 % ellipse(-oid).
  double median_area_95 = 0.0;
};

/// The p-quantile of the chi-square distribution with `dof` (1, 2 or 3) degrees of freedom.
double chi_square_quantile(double p, int dof);

/// (x - mu)^T Sigma^-1 (x - mu) per row, with per-axis variances [N, D] (a diagonal Sigma).
/// A row whose variance is not positive on some axis gives +inf (no ellipse covers it).
std::vector<double> mahalanobis_squared(std::span<const double> estimates, std::span<const double> truth,
                                        std::span<const double> variances, int num_dims);

/// Coverage, log-likelihood and sharpness of per-axis variances [N, D]; all zero for no rows.
coverage_summary summarise_coverage(std::span<const double> estimates, std::span<const double> truth,
                                    std::span<const double> variances, int num_dims);
/// The same from the rows' squared Mahalanobis distances [N] already computed (mahalanobis_squared).
/// With `ellipse_scales` [3] the ellipse of nominal_coverages[k] is ellipse_scales[k] times the
/// variances' (a calibration's ellipses, eval/variance_calibration.h), and so is its area; the
/// log-likelihood stays the Gaussian's.
coverage_summary summarise_coverage(std::span<const double> mahalanobis_squared, std::span<const double> variances,
                                    int num_dims, std::span<const double> ellipse_scales = {});

/// The index of the first variance that is negative, infinite or NaN (no variance at all), if any.
std::optional<std::size_t> first_invalid_variance(std::span<const double> variances);

}  // namespace csipos::eval
