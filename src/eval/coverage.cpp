// SPDX-License-Identifier: MIT
#include "csipos/eval/coverage.h"

#include "csipos/core/check.h"
#include "csipos/eval/metrics.h"

#include <cmath>
#include <limits>
#include <numbers>

namespace csipos::eval {

namespace {

// The chi-square CDF for 1, 2 and 3 degrees of freedom, in closed form.
double chi_square_cdf(double x, int dof) {
  if (x <= 0) return 0.0;
  switch (dof) {
    case 1: return std::erf(std::sqrt(x / 2));
    case 2: return -std::expm1(-x / 2);
    default: return std::erf(std::sqrt(x / 2)) - std::sqrt(2 * x / std::numbers::pi) * std::exp(-x / 2);
  }
}

}  // namespace

double chi_square_quantile(double p, int dof) {
  CSIPOS_CHECK(p > 0 && p < 1 && dof >= 1 && dof <= 3);
  // The CDF is increasing: bisection to the last bit of a double.
  double lo = 0.0, hi = 1.0;
  while (chi_square_cdf(hi, dof) < p) hi *= 2;
  for (int i = 0; i < 200 && hi - lo > 1e-15 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (chi_square_cdf(mid, dof) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

std::vector<double> mahalanobis_squared(std::span<const double> estimates, std::span<const double> truth,
                                        std::span<const double> variances, int num_dims) {
  CSIPOS_CHECK(num_dims >= 1 && num_dims <= 3);
  CSIPOS_CHECK_EQ(estimates.size(), truth.size());
  CSIPOS_CHECK_EQ(estimates.size(), variances.size());
  const auto d = static_cast<std::size_t>(num_dims);
  std::vector<double> out(estimates.size() / d);
  for (std::size_t i = 0; i < out.size(); ++i) {
    double m = 0.0;
    for (std::size_t a = 0; a < d; ++a) {
      const double e = estimates[i * d + a] - truth[i * d + a], v = variances[i * d + a];
      m += v > 0 ? e * e / v : std::numeric_limits<double>::infinity();
    }
    out[i] = m;
  }
  return out;
}

std::optional<std::size_t> first_invalid_variance(std::span<const double> variances) {
  for (std::size_t i = 0; i < variances.size(); ++i) {
    if (!(variances[i] >= 0) || std::isinf(variances[i])) return i;
  }
  return std::nullopt;
}

coverage_summary summarise_coverage(std::span<const double> estimates, std::span<const double> truth,
                                    std::span<const double> variances, int num_dims) {
  return summarise_coverage(mahalanobis_squared(estimates, truth, variances, num_dims), variances, num_dims);
}

coverage_summary summarise_coverage(std::span<const double> m2, std::span<const double> variances, int num_dims,
                                    std::span<const double> ellipse_scales) {
  CSIPOS_CHECK_EQ(m2.size() * static_cast<std::size_t>(num_dims), variances.size());
  CSIPOS_CHECK(ellipse_scales.empty() || ellipse_scales.size() == nominal_coverages.size());
  coverage_summary s;
  s.n = m2.size();
  if (m2.empty()) return s;
  const auto d = static_cast<std::size_t>(num_dims);
  std::array<double, nominal_coverages.size()> radius2{};
  for (std::size_t k = 0; k < radius2.size(); ++k) {
    radius2[k] = chi_square_quantile(nominal_coverages[k], num_dims) * (ellipse_scales.empty() ? 1.0 : ellipse_scales[k]);
  }
  double log_likelihood = 0.0;
  std::vector<double> areas(m2.size());
  // The unit ball's measure in D dimensions: 2, pi, 4/3 pi.
  const double unit_ball = d == 1 ? 2.0 : d == 2 ? std::numbers::pi : 4.0 / 3.0 * std::numbers::pi;
  for (std::size_t i = 0; i < m2.size(); ++i) {
    for (std::size_t k = 0; k < radius2.size(); ++k) s.covered[k] += m2[i] <= radius2[k] ? 1.0 : 0.0;
    double log_det = 0.0;
    for (std::size_t a = 0; a < d; ++a) log_det += std::log(variances[i * d + a]);
    // A variance of 0 claims certainty: the truth is never exactly there, so -inf (not
    // inf - inf), and the ellipse has no area.
    log_likelihood += std::isinf(m2[i]) ? -std::numeric_limits<double>::infinity()
                                        : -0.5 * (m2[i] + log_det + static_cast<double>(d) * std::log(2 * std::numbers::pi));
    // The 95 % ellipse has semi-axes sqrt(r2 v_a): measure = unit ball x r2^(D/2) x sqrt(det).
    areas[i] = unit_ball * std::pow(radius2[2], static_cast<double>(d) / 2) * std::exp(0.5 * log_det);
  }
  for (auto& c : s.covered) c /= static_cast<double>(m2.size());
  s.mean_log_likelihood = log_likelihood / static_cast<double>(m2.size());
  s.median_area_95 = quantile(std::move(areas), 0.5);
  return s;
}

}  // namespace csipos::eval
