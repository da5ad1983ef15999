// SPDX-License-Identifier: MIT
// Distance-error metrics of section V-C: mean (MDE), median, 95th percentile, and the CDF.
#pragma once

#include <cstddef>
#include <span>
#include <utility>
#include <vector>

namespace csipos::eval {

struct error_summary {
  std::size_t n = 0;
  double mean_m = 0.0, median_m = 0.0, p95_m = 0.0;
};

/// |est_i - truth_i| for rows i of [N, D] arrays.
std::vector<double> distance_errors(std::span<const double> estimates, std::span<const double> truth,
                                    int num_dims);

/// The q-quantile (q in [0, 1]) with linear interpolation between order statistics (NumPy's
/// default "linear" method), so results compare one to one with a Python peer.
double quantile(std::vector<double> values, double q);

/// Mean, median and 95th percentile; all 0 for no values.
error_summary summarise(std::span<const double> errors);

/// Empirical CDF at `num_points` evenly spaced error values from 0 to the maximum: (error, share).
std::vector<std::pair<double, double>> error_cdf(std::span<const double> errors, std::size_t num_points);

}  // namespace csipos::eval
