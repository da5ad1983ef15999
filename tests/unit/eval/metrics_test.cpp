// SPDX-License-Identifier: MIT
#include "csipos/eval/metrics.h"

#include <gtest/gtest.h>

#include <cmath>

namespace csipos::eval {
namespace {

TEST(metrics, distance_errors_are_euclidean_per_row) {
  const std::vector<double> est{0, 0, 3, 4, 1, 1}, truth{0, 0, 0, 0, 1, 2};
  EXPECT_EQ(distance_errors(est, truth, 2), (std::vector<double>{0, 5, 1}));
}

TEST(metrics, quantiles_match_numpys_linear_method) {
  // numpy.percentile([1, 2, 3, 4, 10], [50, 95]) == [3.0, 8.8]
  const std::vector<double> v{10, 1, 3, 2, 4};
  EXPECT_DOUBLE_EQ(quantile(v, 0.5), 3.0);
  EXPECT_NEAR(quantile(v, 0.95), 8.8, 1e-12);
  EXPECT_DOUBLE_EQ(quantile(v, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(quantile(v, 1.0), 10.0);
  const auto s = summarise(v);
  EXPECT_EQ(s.n, 5u);
  EXPECT_DOUBLE_EQ(s.mean_m, 4.0);
  EXPECT_DOUBLE_EQ(s.median_m, 3.0);
}

TEST(metrics, absurd_but_finite_estimates_give_finite_statistics) {
  // 1e200 m off on both axes is 1.41e200 m away (squaring would give inf); a median at a sample
  // is that sample even beside an error of 1.4e308 m (0 x inf is NaN); the mean of two such
  // errors does not overflow.
  EXPECT_DOUBLE_EQ(distance_errors(std::vector<double>{1e200, 1e200}, std::vector<double>{0, 0}, 2)[0], std::sqrt(2.0) * 1e200);
  EXPECT_DOUBLE_EQ(distance_errors(std::vector<double>{1, 2, 2}, std::vector<double>{0, 0, 0}, 3)[0], 3.0);
  const auto e = distance_errors(std::vector<double>{1, 0, 1e308, 1e308, 2, 0, 1e308, 1e308, 3, 0},
                                 std::vector<double>(10, 0.0), 2);
  const auto s = summarise(e);
  EXPECT_TRUE(std::isfinite(e[1]));
  EXPECT_DOUBLE_EQ(s.median_m, 3.0);
  EXPECT_TRUE(std::isfinite(s.mean_m));
  EXPECT_NEAR(s.mean_m / (0.4 * std::sqrt(2.0) * 1e308), 1.0, 1e-12);
}

TEST(metrics, cdf_rises_from_the_share_of_zero_errors_to_one) {
  const std::vector<double> v{0, 1, 1, 2};
  const auto cdf = error_cdf(v, 3);
  ASSERT_EQ(cdf.size(), 3u);
  EXPECT_DOUBLE_EQ(cdf[0].second, 0.25);
  EXPECT_DOUBLE_EQ(cdf[1].second, 0.75);
  EXPECT_DOUBLE_EQ(cdf[2].second, 1.0);
  EXPECT_TRUE(error_cdf({}, 5).empty());
}

}  // namespace
}  // namespace csipos::eval
