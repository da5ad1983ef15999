// SPDX-License-Identifier: MIT
#include "csipos/eval/coverage.h"

#include "csipos/core/rng.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

namespace csipos::eval {
namespace {

TEST(coverage, chi_square_quantiles_are_the_tabulated_ones) {
  // scipy.stats.chi2.ppf
  EXPECT_NEAR(chi_square_quantile(0.95, 1), 3.841458820694124, 1e-12);
  EXPECT_NEAR(chi_square_quantile(0.50, 2), 1.3862943611198906, 1e-12);  // 2 ln 2
  EXPECT_NEAR(chi_square_quantile(0.95, 2), 5.991464547107979, 1e-12);
  EXPECT_NEAR(chi_square_quantile(0.50, 3), 2.3659738843753377, 1e-12);
  EXPECT_NEAR(chi_square_quantile(0.95, 3), 7.814727903251178, 1e-12);
}

// Errors drawn from the stated covariance cover each nominal share within binomial error, and
// their log-likelihood and ellipse area are the Gaussian's closed forms.
TEST(coverage, gaussian_errors_of_the_stated_covariance_cover_nominally) {
  for (const int d : {2, 3}) {
    const std::size_t n = 20000;
    rng r(7 + static_cast<std::uint64_t>(d));
    const double sigma[3] = {0.05, 0.12, 0.3};
    std::vector<double> est(n * d), truth(n * d), var(n * d);
    for (std::size_t i = 0; i < n; ++i) {
      for (int a = 0; a < d; ++a) {
        const auto k = i * d + static_cast<std::size_t>(a);
        truth[k] = r.uniform(0, 4);
        est[k] = truth[k] + sigma[a] * r.normal();
        var[k] = sigma[a] * sigma[a];
      }
    }
    const auto s = summarise_coverage(est, truth, var, d);
    ASSERT_EQ(s.n, n);
    for (std::size_t k = 0; k < nominal_coverages.size(); ++k) {
      const double p = nominal_coverages[k], se = std::sqrt(p * (1 - p) / static_cast<double>(n));
      EXPECT_NEAR(s.covered[k], p, 4 * se) << d << "-D, nominal " << p;
    }
    double log_det = 0.0;
    for (int a = 0; a < d; ++a) log_det += 2 * std::log(sigma[a]);
    const double expected_ll = -0.5 * (d + log_det + d * std::log(2 * std::numbers::pi));
    EXPECT_NEAR(s.mean_log_likelihood, expected_ll, 0.05);  // the mean of chi-square/2 varies by ~0.01
    const double unit_ball = d == 2 ? std::numbers::pi : 4.0 / 3.0 * std::numbers::pi;
    EXPECT_NEAR(s.median_area_95, unit_ball * std::pow(chi_square_quantile(0.95, d), d / 2.0) * std::exp(0.5 * log_det),
                1e-12);
  }
}

// Overconfident covariances (a quarter of the true variance) cover far less than nominal; no
// variance at all covers nothing.
TEST(coverage, overconfident_and_missing_variances_cover_less) {
  const std::size_t n = 5000;
  rng r(3);
  std::vector<double> est(2 * n), truth(2 * n, 0.0), var(2 * n, 0.25 * 0.01);
  for (auto& e : est) e = 0.1 * r.normal();
  const auto s = summarise_coverage(est, truth, var, 2);
  EXPECT_LT(s.covered[0], 0.2);  // 1 - exp(-2 ln2 / 8 ... ) = 1 - 2^-0.25 = 0.159
  EXPECT_NEAR(s.covered[0], 1 - std::pow(2.0, -0.25), 0.02);
  std::fill(var.begin(), var.end(), 0.0);
  const auto none = summarise_coverage(est, truth, var, 2);
  EXPECT_EQ(none.covered[2], 0.0);
  EXPECT_EQ(none.mean_log_likelihood, -std::numeric_limits<double>::infinity());
  EXPECT_EQ(none.median_area_95, 0.0);
  EXPECT_EQ(summarise_coverage({}, {}, {}, 2).n, 0u);
}

}  // namespace
}  // namespace csipos::eval
