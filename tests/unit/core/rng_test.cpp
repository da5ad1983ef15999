// SPDX-License-Identifier: MIT
#include "csipos/core/rng.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace csipos {
namespace {

constexpr int num_draws = 200'000;
// Five standard errors of a mean of num_draws unit-variance draws: fails by chance ~1e-6.
const double mean_tolerance = 5.0 / std::sqrt(num_draws);

TEST(rng, same_seed_gives_same_sequence) {
  rng a(42), b(42);
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(a(), b());
}

TEST(rng, derived_streams_differ) {
  std::set<std::uint64_t> first_draws;
  for (std::uint64_t stream = 0; stream < 1000; ++stream) {
    first_draws.insert(rng(derive_seed(7, stream))());
  }
  EXPECT_EQ(first_draws.size(), 1000u);
}

TEST(rng, uniform_has_unit_interval_moments) {
  rng r(1);
  double sum = 0.0, sum_sq = 0.0;
  for (int i = 0; i < num_draws; ++i) {
    const double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    sum_sq += u * u;
  }
  // Var(U) = 1/12, so the standard error of the mean is sqrt(1/12) / sqrt(N).
  EXPECT_NEAR(sum / num_draws, 0.5, mean_tolerance * std::sqrt(1.0 / 12.0));
  EXPECT_NEAR(sum_sq / num_draws, 1.0 / 3.0, 0.01);
}

TEST(rng, normal_has_zero_mean_unit_variance) {
  rng r(2);
  double sum = 0.0, sum_sq = 0.0;
  for (int i = 0; i < num_draws; ++i) {
    const double x = r.normal();
    sum += x;
    sum_sq += x * x;
  }
  EXPECT_NEAR(sum / num_draws, 0.0, mean_tolerance);
  // Var of x^2 is 2, so the standard error of the second moment is sqrt(2/N).
  EXPECT_NEAR(sum_sq / num_draws, 1.0, 5.0 * std::sqrt(2.0 / num_draws));
}

TEST(rng, normal_matches_the_gaussian_cdf_including_the_tails) {
  rng r(11);
  constexpr int n = 1'000'000;
  int below_minus_1 = 0, below_0 = 0, above_2 = 0, beyond_3_5 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = r.normal();
    below_minus_1 += x < -1.0;
    below_0 += x < 0.0;
    above_2 += x > 2.0;
    beyond_3_5 += std::abs(x) > 3.5;  // the ziggurat's tail branch starts at 3.44
  }
  // Expected probabilities from Phi; each bound is 5 binomial standard errors.
  auto expect_fraction = [&](int count, double p) {
    EXPECT_NEAR(count / double(n), p, 5.0 * std::sqrt(p * (1 - p) / n)) << p;
  };
  expect_fraction(below_minus_1, 0.15865525393145707);
  expect_fraction(below_0, 0.5);
  expect_fraction(above_2, 0.022750131948179209);
  expect_fraction(beyond_3_5, 4.6525816723839e-4);
}

TEST(rng, complex_normal_has_requested_variance) {
  rng r(3);
  const double variance = 2.5;
  double power = 0.0, real_power = 0.0;
  for (int i = 0; i < num_draws; ++i) {
    const cf64 z = r.complex_normal(variance);
    power += std::norm(z);
    real_power += z.real() * z.real();
  }
  // |z|^2 is exponential with mean and standard deviation `variance`.
  EXPECT_NEAR(power / num_draws, variance, 5.0 * variance / std::sqrt(num_draws));
  EXPECT_NEAR(real_power / num_draws, variance / 2, 0.02 * variance);
}

TEST(rng, uniform_index_stays_in_range_and_covers_it) {
  rng r(4);
  std::set<std::uint64_t> seen;
  for (int i = 0; i < 10'000; ++i) {
    const auto k = r.uniform_index(17);
    ASSERT_LT(k, 17u);
    seen.insert(k);
  }
  EXPECT_EQ(seen.size(), 17u);
}

}  // namespace
}  // namespace csipos
