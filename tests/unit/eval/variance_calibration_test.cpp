// SPDX-License-Identifier: MIT
#include "csipos/eval/variance_calibration.h"

#include "csipos/core/rng.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cmath>
#include <limits>

namespace csipos::eval {
namespace {

// Errors of a Gaussian k^2 times wider than stated: the fitted scale is k^2, within the
// sampling error of the quantiles, and the calibrated ellipses cover nominally.
TEST(variance_calibration, recovers_the_factor_by_which_variances_understate) {
  for (const int d : {2, 3}) {
    for (const double k2 : {0.04, 1.0, 9.0}) {
      const std::size_t n = 20000;
      rng r(11 + static_cast<std::uint64_t>(d));
      std::vector<double> est(n * d), truth(n * d, 0.0), var(n * d);
      for (std::size_t i = 0; i < n * d; ++i) {
        const double sigma = 0.02 + 0.3 * r.uniform(0, 1);  // heteroscedastic, each row honest up to k^2
        est[i] = std::sqrt(k2) * sigma * r.normal();
        var[i] = sigma * sigma;
      }
      const auto c = fit_variance_calibration(mahalanobis_squared(est, truth, var, d), d);
      ASSERT_TRUE(c.fitted());
      EXPECT_EQ(c.num_rows, n);
      EXPECT_NEAR(c.variance_scale / k2, 1.0, 0.05) << d << "-D, k^2 = " << k2;
      ASSERT_EQ(c.calibrated_covered.size(), nominal_coverages.size());
      for (std::size_t l = 0; l < nominal_coverages.size(); ++l) {
        EXPECT_NEAR(c.calibrated_covered[l], nominal_coverages[l], 0.01);
      }
      // The scale applied covers as the fit says its Gaussian does.
      calibrate(c, var);
      const auto s = summarise_coverage(est, truth, var, d);
      for (std::size_t l = 0; l < nominal_coverages.size(); ++l) EXPECT_DOUBLE_EQ(s.covered[l], c.gaussian_covered[l]);
      // Gaussian errors: every level's own scale is the one scale, to sampling error.
      for (const double sl : c.level_scales) EXPECT_NEAR(sl / k2, 1.0, 0.05);
    }
  }
}

// The fit is the minimax one: no scale on a fine sweep has a smaller largest gap.
TEST(variance_calibration, no_scale_has_a_smaller_largest_gap) {
  rng r(3);
  std::vector<double> m2(400);
  // Heavy-tailed distances (a t-like mixture): no scale matches every level.
  for (auto& m : m2) m = (r.uniform(0, 1) < 0.85 ? 1.0 : 25.0) * (std::pow(r.normal(), 2) + std::pow(r.normal(), 2));
  const auto c = fit_variance_calibration(m2, 2);
  std::sort(m2.begin(), m2.end());
  const double best = largest_coverage_gap(m2, 2, c.variance_scale);
  for (double s = 1e-3; s < 1e3; s *= 1.01) EXPECT_GE(largest_coverage_gap(m2, 2, s), best - 1e-12) << s;
}

// Each level's scale is the split-conformal quantile: its ellipses hold at least p of the rows
// they were fitted on and, on fresh rows drawn alike, p within binomial error, even where the
// errors are a heavy-tailed mixture no one Gaussian describes.
TEST(variance_calibration, each_level_holds_its_share_of_rows_drawn_alike) {
  const auto draw = [](std::uint64_t seed, std::size_t n) {
    rng r(seed);
    std::vector<double> m2(n);
    for (auto& m : m2) m = (r.uniform(0, 1) < 0.85 ? 0.3 : 30.0) * (std::pow(r.normal(), 2) + std::pow(r.normal(), 2));
    return m2;
  };
  const auto held = draw(5, 2000), fresh = draw(6, 20000);
  const auto c = fit_variance_calibration(held, 2);
  ASSERT_EQ(c.level_scales.size(), nominal_coverages.size());
  // The Gaussian misses some level by far more than the binomial error; the calibrated ellipses none.
  double gaussian_gap = 0.0;
  for (std::size_t k = 0; k < nominal_coverages.size(); ++k) gaussian_gap = std::max(gaussian_gap, std::abs(c.gaussian_covered[k] - nominal_coverages[k]));
  EXPECT_GT(gaussian_gap, 0.05);
  const auto scales = c.ellipse_scales();
  for (std::size_t k = 0; k < nominal_coverages.size(); ++k) {
    const double p = nominal_coverages[k];
    EXPECT_GE(c.calibrated_covered[k], p);
    EXPECT_LE(c.calibrated_covered[k], p + 2.0 / 2000);
    const double r2 = chi_square_quantile(p, 2) * c.level_scales[k];
    const double share = static_cast<double>(std::count_if(fresh.begin(), fresh.end(), [&](double m) { return m <= r2; })) / 20000.0;
    EXPECT_NEAR(share, p, 4 * std::sqrt(p * (1 - p) / 2000)) << p;
    EXPECT_DOUBLE_EQ(scales[k] * c.variance_scale, c.level_scales[k]);
  }
  // Their coverage as summarise_coverage states it with the ellipse scales on the calibrated
  // variances: the same rows, but for the one on the boundary, which rounding may put either side.
  std::vector<double> var(2 * held.size(), c.variance_scale), scaled(held.size());
  for (std::size_t i = 0; i < held.size(); ++i) scaled[i] = held[i] / c.variance_scale;
  const auto s = summarise_coverage(scaled, var, 2, scales);
  for (std::size_t k = 0; k < nominal_coverages.size(); ++k) EXPECT_NEAR(s.covered[k], c.calibrated_covered[k], 1.0 / 2000 + 1e-12);
}

TEST(variance_calibration, too_few_rows_or_no_finite_distance_fit_nothing) {
  std::vector<double> few(min_calibration_rows - 1, 1.0);
  EXPECT_FALSE(fit_variance_calibration(few, 2).fitted());
  EXPECT_EQ(fit_variance_calibration(few, 2).variance_scale, 1.0);
  std::vector<double> all_inf(200, std::numeric_limits<double>::infinity());
  EXPECT_FALSE(fit_variance_calibration(all_inf, 2).fitted());
  // A few zero-variance rows (infinite distance, given as distances: the estimate-based overload
  // floors variances first) count as uncovered at every scale; the rest are fitted.
  std::vector<double> some(200);
  for (std::size_t i = 0; i < some.size(); ++i) some[i] = 0.01 * static_cast<double>(i + 1);
  std::fill(some.begin() + 195, some.end(), std::numeric_limits<double>::infinity());
  const auto c = fit_variance_calibration(some, 2);
  ASSERT_TRUE(c.fitted());
  EXPECT_LE(c.calibrated_covered.back(), 0.975 + 1e-12);
  // So many that no finite 95 % ellipse holds 95 % of the rows: nothing is fitted.
  std::fill(some.begin() + 180, some.end(), std::numeric_limits<double>::infinity());
  EXPECT_FALSE(fit_variance_calibration(some, 2).fitted());
}

}  // namespace
}  // namespace csipos::eval
