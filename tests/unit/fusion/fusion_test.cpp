// SPDX-License-Identifier: MIT
#include "csipos/core/error.h"
#include "csipos/core/rng.h"
#include "csipos/fusion/averaging.h"
#include "csipos/fusion/fuse.h"
#include "csipos/fusion/gaussian_conflation.h"
#include "csipos/fusion/linear_fusion.h"
#include "csipos/fusion/probability_conflation.h"
#include "csipos/fusion/transfer.h"
#include "csipos/grid/grid.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <numeric>

namespace csipos::fusion {
namespace {

std::vector<float> random_pmf(rng& r, std::size_t k, double sharpness) {
  std::vector<float> p(k);
  double s = 0.0;
  for (auto& v : p) s += (v = static_cast<float>(std::exp(sharpness * r.normal())));
  for (auto& v : p) v = static_cast<float>(v / s);
  return p;
}

std::vector<float> stack(const std::vector<float>& a, const std::vector<float>& b) {
  auto s = a;
  s.insert(s.end(), b.begin(), b.end());
  return s;
}

TEST(probability_conflation, is_the_normalised_product) {
  rng r(1);
  const auto a = random_pmf(r, 30, 1.0), b = random_pmf(r, 30, 1.0);
  std::vector<float> fused(30);
  const auto result = conflate_maps(stack(a, b), 2, {}, fused);
  EXPECT_FALSE(result.floored);
  double z = 0.0;
  for (std::size_t k = 0; k < 30; ++k) z += double(a[k]) * b[k];
  for (std::size_t k = 0; k < 30; ++k) EXPECT_NEAR(fused[k], a[k] * double(b[k]) / z, 1e-6);
}

TEST(probability_conflation, is_symmetric_in_its_inputs) {
  rng r(2);
  const auto a = random_pmf(r, 50, 2.0), b = random_pmf(r, 50, 2.0), c = random_pmf(r, 50, 2.0);
  std::vector<float> abc(50), cab(50);
  conflate_maps(stack(stack(a, b), c), 3, {}, abc);
  conflate_maps(stack(stack(c, a), b), 3, {}, cab);
  for (std::size_t k = 0; k < 50; ++k) EXPECT_NEAR(abc[k], cab[k], 1e-7);
}

TEST(probability_conflation, a_uniform_map_changes_nothing) {
  rng r(3);
  const auto a = random_pmf(r, 40, 3.0);
  const std::vector<float> uniform(40, 1.0f / 40);
  std::vector<float> fused(40);
  conflate_maps(stack(a, uniform), 2, {}, fused);
  for (std::size_t k = 0; k < 40; ++k) EXPECT_NEAR(fused[k], a[k], 1e-6 * (1 + a[k]));
}

TEST(probability_conflation, disjoint_confident_maps_follow_the_floor_rule) {
  // Map a is certain of point 0, map b of point 3; everything else is exactly zero, so the
  // plain product is 0 everywhere. The documented rule: every point scores
  // sum_b log max(p, floor); points 0 and 3 tie (one certain map, one floor each) and share the
  // mass, the rest get floor^2 / floor ~ 1e-30 of it. No NaN.
  std::vector<float> a(6, 0.0f), b(6, 0.0f), fused(6);
  a[0] = 1.0f;
  b[3] = 1.0f;
  const auto result = conflate_maps(stack(a, b), 2, {}, fused);
  EXPECT_TRUE(result.floored);
  for (const float v : fused) EXPECT_TRUE(std::isfinite(v));
  EXPECT_NEAR(fused[0], 0.5f, 1e-6);
  EXPECT_NEAR(fused[3], 0.5f, 1e-6);
  EXPECT_NEAR(std::accumulate(fused.begin(), fused.end(), 0.0), 1.0, 1e-6);
}

TEST(probability_conflation, temperature_b_is_the_normalised_geometric_mean) {
  rng r(4);
  const auto a = random_pmf(r, 20, 2.0), b = random_pmf(r, 20, 2.0);
  std::vector<float> fused(20);
  conflate_maps(stack(a, b), 2, {.temperature = 2.0}, fused);
  double z = 0.0;
  for (std::size_t k = 0; k < 20; ++k) z += std::sqrt(double(a[k]) * b[k]);
  for (std::size_t k = 0; k < 20; ++k) EXPECT_NEAR(fused[k], std::sqrt(double(a[k]) * b[k]) / z, 1e-6);
  EXPECT_THROW(validate(conflation_config{.temperature = 0.0}), error);
}

TEST(gaussian_conflation, equals_the_closed_form_for_two_estimates) {
  // Two 2-D estimates: x = (m1 s2^2 + m2 s1^2) / (s1^2 + s2^2), var = s1^2 s2^2 / (s1^2 + s2^2).
  const std::vector<double> mu{1.0, 2.0, 3.0, -1.0}, var{0.04, 0.09, 0.01, 0.01};
  std::vector<double> x(2), v(2);
  gaussian_conflation(mu, var, 2, x, v);
  EXPECT_NEAR(x[0], (1.0 * 0.01 + 3.0 * 0.04) / 0.05, 1e-12);
  EXPECT_NEAR(v[0], 0.04 * 0.01 / 0.05, 1e-12);
  EXPECT_NEAR(x[1], (2.0 * 0.01 + -1.0 * 0.09) / 0.10, 1e-12);
  EXPECT_NEAR(v[1], 0.09 * 0.01 / 0.10, 1e-12);
  // Symmetric, and equal variances give averaging.
  const std::vector<double> mu_swapped{3.0, -1.0, 1.0, 2.0}, var_swapped{0.01, 0.01, 0.04, 0.09};
  std::vector<double> xs(2), vs(2), avg(2);
  gaussian_conflation(mu_swapped, var_swapped, 2, xs, vs);
  EXPECT_NEAR(xs[0], x[0], 1e-14);
  EXPECT_NEAR(vs[1], v[1], 1e-14);
  gaussian_conflation(mu, std::vector<double>(4, 0.3), 2, xs, vs);
  average_means(mu, 2, avg);
  EXPECT_NEAR(xs[0], avg[0], 1e-14);
  EXPECT_NEAR(xs[1], avg[1], 1e-14);
}

TEST(gaussian_conflation_full, diagonal_covariances_give_the_per_axis_form) {
  rng r(11);
  for (const int d : {2, 3}) {
    const std::size_t du = static_cast<std::size_t>(d);
    std::vector<double> mu(3 * du), var(3 * du), cov(3 * du * du, 0.0);
    for (std::size_t i = 0; i < mu.size(); ++i) {
      mu[i] = r.normal();
      var[i] = 0.01 + 0.1 * r.uniform();
      cov[(i / du) * du * du + (i % du) * du + (i % du)] = var[i];
    }
    std::vector<double> x(du), v(du), xf(du), cf(du * du);
    gaussian_conflation(mu, var, d, x, v, 1e-12);
    gaussian_conflation_full(mu, cov, d, xf, cf, 1e-12);
    for (std::size_t j = 0; j < du; ++j) {
      EXPECT_NEAR(xf[j], x[j], 1e-9) << d;
      EXPECT_NEAR(cf[j * du + j], v[j], 1e-9) << d;
    }
  }
}

TEST(gaussian_conflation_full, two_crossing_ridges_meet_where_the_lines_cross) {
  // Two maps, each sure across its ridge (1 mm) and unsure along it (1 m): AP 1's ridge is the
  // line y = x through (0, 0), AP 2's the line y = -x + 2 through (2, 0). Their product sits
  // at the crossing (1, 1) - where the per-axis form only averages the two means to (1, 0).
  const double along = 1.0, across = 1e-6;
  const auto ridge = [&](double angle) {
    const double c = std::cos(angle), s = std::sin(angle);
    return std::vector<double>{along * c * c + across * s * s, (along - across) * c * s,
                               (along - across) * c * s, along * s * s + across * c * c};
  };
  const auto c1 = ridge(std::numbers::pi / 4), c2 = ridge(3 * std::numbers::pi / 4);
  std::vector<double> mu{0.0, 0.0, 2.0, 0.0}, cov(c1);
  cov.insert(cov.end(), c2.begin(), c2.end());
  std::vector<double> x(2), c(4);
  gaussian_conflation_full(mu, cov, 2, x, c, 1e-12);
  EXPECT_NEAR(x[0], 1.0, 1e-4);
  EXPECT_NEAR(x[1], 1.0, 1e-4);
  std::vector<double> xd(2), vd(2);
  gaussian_conflation(mu, std::vector<double>{c1[0], c1[3], c2[0], c2[3]}, 2, xd, vd);
  EXPECT_NEAR(xd[1], 0.0, 1e-9);
  // The fused covariance is the inverse of the summed precisions, (1/along + 1/across) I; with a
  // milder ridge (1 m^2 along, 0.01 m^2 across) that is 1/101, distinct from `across` alone.
  const auto mild = [](double angle) {
    const double co = std::cos(angle), si = std::sin(angle), a = 1.0, b = 0.01;
    return std::vector<double>{a * co * co + b * si * si, (a - b) * co * si, (a - b) * co * si, a * si * si + b * co * co};
  };
  std::vector<double> mild_cov = mild(std::numbers::pi / 4);
  const auto m2 = mild(3 * std::numbers::pi / 4);
  mild_cov.insert(mild_cov.end(), m2.begin(), m2.end());
  gaussian_conflation_full(mu, mild_cov, 2, x, c, 1e-15);
  EXPECT_NEAR(c[0], 1.0 / 101.0, 1e-12);
  EXPECT_NEAR(c[3], 1.0 / 101.0, 1e-12);
  EXPECT_NEAR(c[1], 0.0, 1e-12);
}

TEST(gaussian_conflation_full, equals_the_product_of_densities_integrated_numerically) {
  // Three correlated 2-D Gaussians: the mean of their pointwise product, integrated on a fine
  // lattice, is the closed form's x_hat.
  const std::vector<double> mu{0.1, 0.2, 0.4, -0.1, -0.2, 0.3};
  const std::vector<double> cov{0.04, 0.01, 0.01, 0.02, 0.03, -0.012, -0.012, 0.05, 0.02, 0.0, 0.0, 0.08};
  std::vector<double> x(2), c(4);
  gaussian_conflation_full(mu, cov, 2, x, c, 1e-12);
  double w = 0.0, wx = 0.0, wy = 0.0, wxx = 0.0;
  for (int i = -400; i <= 400; ++i) {
    for (int j = -400; j <= 400; ++j) {
      const double px = 0.0025 * i, py = 0.0025 * j;
      double log_density = 0.0;
      for (std::size_t b = 0; b < 3; ++b) {
        const double a = cov[4 * b], bb = cov[4 * b + 1], dd = cov[4 * b + 3], det = a * dd - bb * bb;
        const double ex = px - mu[2 * b], ey = py - mu[2 * b + 1];
        log_density -= 0.5 * (dd * ex * ex - 2 * bb * ex * ey + a * ey * ey) / det;
      }
      const double v = std::exp(log_density);
      w += v, wx += v * px, wy += v * py;
      wxx += v * px * px;
    }
  }
  EXPECT_NEAR(x[0], wx / w, 1e-6);
  EXPECT_NEAR(x[1], wy / w, 1e-6);
  EXPECT_NEAR(c[0], wxx / w - (wx / w) * (wx / w), 1e-6);
  EXPECT_EQ(transfer_reals(method::gaussian_conflation_full, 484, 2, 2), 10u);
  EXPECT_EQ(method_from_string("gauss-full"), method::gaussian_conflation_full);
}

TEST(gaussian_conflation_full, one_correlated_3d_map_comes_back_as_itself) {
  // B' = 1: C = ((C_1 + floor I)^-1)^-1, x = mu - every cofactor of the 3 x 3 inverse, twice.
  const std::vector<double> mu{0.3, -1.2, 2.0};
  const std::vector<double> cov{0.05, 0.012, -0.007, 0.012, 0.03, 0.004, -0.007, 0.004, 0.02};
  std::vector<double> x(3), c(9);
  gaussian_conflation_full(mu, cov, 3, x, c, 1e-6);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_NEAR(x[i], mu[i], 1e-12);
  for (std::size_t i = 0; i < 9; ++i) EXPECT_NEAR(c[i], cov[i] + (i % 4 == 0 ? 1e-6 : 0.0), 1e-12) << i;
}

TEST(gaussian_conflation, a_zero_variance_is_floored_not_infinite) {
  const std::vector<double> mu{1.0, 0.0}, var{0.0, 0.01};
  std::vector<double> x(1), v(1);
  gaussian_conflation(mu, var, 1, x, v);
  EXPECT_TRUE(std::isfinite(x[0]));
  EXPECT_NEAR(x[0], 1.0, 1e-3);  // nearly all weight on the confident map
  EXPECT_NEAR(v[0], 1.0 / (1e6 + 100), 1e-12);
}

// A 1-D line grid with two maps per sample: map 1 is unbiased, map 2 reads 0.3 m too high.
struct fusion_problem {
  std::vector<double> grid;
  std::vector<float> maps;
  std::vector<double> positions;
  std::size_t n = 0;
};

fusion_problem make_problem(std::size_t n, std::uint64_t seed) {
  fusion_problem p;
  p.n = n;
  for (int k = 0; k < 21; ++k) p.grid.push_back(k * 0.1);
  rng r(seed);
  const auto tent = [&](double x, std::vector<float>& out) {  // bilinear weights on the line
    const double u = std::clamp(x, 0.0, 2.0) / 0.1;
    const auto i = std::min<std::size_t>(19, static_cast<std::size_t>(u));
    for (int k = 0; k < 21; ++k) out.push_back(0.0f);
    out[out.size() - 21 + i] = static_cast<float>(1.0 - (u - double(i)));
    out[out.size() - 21 + i + 1] = static_cast<float>(u - double(i));
  };
  for (std::size_t s = 0; s < n; ++s) {
    const double x = r.uniform(0.2, 1.6);
    p.positions.push_back(x);
    tent(x + 0.02 * r.normal(), p.maps);
    tent(x + 0.3 + 0.02 * r.normal(), p.maps);
  }
  return p;
}

TEST(linear_fusion, before_training_equals_averaging_exactly) {
  rng r(5);
  std::vector<double> grid;
  for (int i = 0; i < 25; ++i) grid.push_back(r.uniform()), grid.push_back(r.uniform());
  const auto f = linear_fusion::averaging(grid, 2, 3);
  const auto a = random_pmf(r, 25, 1.0), b = random_pmf(r, 25, 1.0), c = random_pmf(r, 25, 1.0);
  std::vector<double> means, x(2), avg(2);
  for (const auto* p : {&a, &b, &c}) {
    double mx = 0, my = 0;
    for (std::size_t k = 0; k < 25; ++k) mx += (*p)[k] * grid[2 * k], my += (*p)[k] * grid[2 * k + 1];
    means.push_back(mx);
    means.push_back(my);
  }
  f.apply(stack(stack(a, b), c), x);
  average_means(means, 2, avg);
  EXPECT_NEAR(x[0], avg[0], 1e-12);
  EXPECT_NEAR(x[1], avg[1], 1e-12);
}

TEST(linear_fusion, training_learns_to_correct_a_biased_map) {
  const auto train = make_problem(3000, 1), test = make_problem(500, 2);
  auto f = linear_fusion::averaging(train.grid, 1, 2);
  const auto mde = [&](const linear_fusion& fu) {
    double s = 0.0, x = 0.0;
    for (std::size_t i = 0; i < test.n; ++i) {
      fu.apply(std::span<const float>(test.maps).subspan(i * 42, 42), std::span<double>(&x, 1));
      s += std::abs(x - test.positions[i]);
    }
    return s / static_cast<double>(test.n);
  };
  const double before = mde(f);
  EXPECT_NEAR(before, 0.15, 0.01);  // averaging inherits half of map 2's 0.3 m bias
  const auto report = f.train(train.maps, train.positions, train.n, {.epochs = 60, .batch_size = 64, .learning_rate = 3e-3});
  EXPECT_LT(report.train_mde.back(), report.train_mde.front());
  EXPECT_GT(report.best_epoch, 0);
  EXPECT_EQ(report.num_validation, 300u);
  // Ignoring map 2 (or subtracting its bias) gives the map-1 noise level, 0.02 m * sqrt(2/pi).
  EXPECT_LT(mde(f), 0.03);
}

TEST(linear_fusion, a_training_that_only_hurts_keeps_the_averaging_weights) {
  // A step size of 5 m per unit probability throws the weights far off the averaging start
  // on the first batch; every epoch scores worse on the held-out rows, so averaging (epoch 0) is
  // kept, bit for bit.
  const auto train = make_problem(2000, 3);
  auto f = linear_fusion::averaging(train.grid, 1, 2);
  const auto before = std::vector<double>(f.weights().begin(), f.weights().end());
  const auto report = f.train(train.maps, train.positions, train.n, {.epochs = 5, .batch_size = 64, .learning_rate = 5.0, .validation_fraction = 0.3});
  EXPECT_EQ(report.best_epoch, 0);
  EXPECT_EQ(report.num_validation, 600u);
  for (std::size_t e = 1; e < report.validation_mde.size(); ++e) EXPECT_GT(report.validation_mde[e], report.validation_mde[0]);
  EXPECT_EQ(std::vector<double>(f.weights().begin(), f.weights().end()), before);
  EXPECT_THROW(validate(linear_fusion_config{.validation_fraction = 0.5}), error);
}

// The layer's error covariance is E[e e^T] of the kept weights (here on every row: no hold-out),
// about zero, so a bias counts; weights written out and read back apply identically.
TEST(linear_fusion, reports_its_error_covariance_and_comes_back_from_its_weights) {
  const auto train = make_problem(400, 4);
  auto f = linear_fusion::averaging(train.grid, 1, 2);
  const auto report = f.train(train.maps, train.positions, train.n, {.epochs = 2, .batch_size = 64, .validation_fraction = 0.0});
  double second_moment = 0.0, x = 0.0, y = 0.0;
  const auto back = linear_fusion::from_weights(std::vector<double>(f.weights().begin(), f.weights().end()), 1, 2, 21);
  for (std::size_t i = 0; i < train.n; ++i) {
    const auto maps = std::span<const float>(train.maps).subspan(i * 42, 42);
    f.apply(maps, std::span<double>(&x, 1));
    back.apply(maps, std::span<double>(&y, 1));
    EXPECT_EQ(x, y);
    second_moment += (x - train.positions[i]) * (x - train.positions[i]) / static_cast<double>(train.n);
  }
  ASSERT_EQ(report.residual_covariance.size(), 1u);
  EXPECT_NEAR(report.residual_covariance[0], second_moment, 1e-12 * second_moment);
  EXPECT_THAT([] { linear_fusion::from_weights(std::vector<double>(41), 1, 2, 21); },
              testing::ThrowsMessage<error>(testing::HasSubstr("41 values for D = 1, B' = 2, K = 21")));
  EXPECT_THAT([] { linear_fusion::from_weights({0.0, std::nan("")}, 1, 1, 2); },
              testing::ThrowsMessage<error>(testing::HasSubstr("value 1 is nan")));
}

TEST(transfer, reals_per_method) {
  EXPECT_EQ(transfer_reals(method::probability_conflation, 484, 4, 2), 1936u);
  EXPECT_EQ(transfer_reals(method::nn_fusion, 484, 2, 2), 968u);
  EXPECT_EQ(transfer_reals(method::gaussian_conflation, 484, 4, 2), 16u);
  EXPECT_EQ(transfer_reals(method::averaging, 484, 4, 2), 8u);
  for (const auto m : {method::averaging, method::probability_conflation, method::gaussian_conflation, method::nn_fusion}) {
    EXPECT_EQ(method_from_string(to_string(m)), m);
  }
  EXPECT_THROW(method_from_string("median"), error);
}

// Two maps on a 3 x 3 grid, as estimates: every rule fuses them the same whether or not it is
// given the inputs it does not read (maps left out, variances zeroed, no grid, no layer), and
// differently when one it reads is changed. So reads() is what fuse() really reads.
// A 3 x 3 grid over 2 m and two maps on it, one central, one in a corner: [2, 9].
grid::grid three_by_three() {
  const double lo[2] = {0.0, 0.0}, hi[2] = {2.0, 2.0};
  const int counts[2] = {3, 3};
  return grid::make_regular_grid(lo, hi, counts);
}
const std::vector<float> two_maps = {0.05f, 0.1f, 0.05f, 0.1f, 0.4f, 0.1f, 0.05f, 0.1f, 0.05f,
                                     0.0f,  0.0f, 0.1f,  0.0f, 0.2f, 0.3f, 0.0f,  0.1f, 0.3f};

TEST(fuse, reads_only_what_reads_says) {
  const auto g = three_by_three();
  const auto& maps = two_maps;
  const std::vector<float> other_maps = {0.1f, 0.1f, 0.1f, 0.1f, 0.2f, 0.1f, 0.1f, 0.1f, 0.1f,
                                         0.3f, 0.0f, 0.1f, 0.0f, 0.2f, 0.1f, 0.0f, 0.1f, 0.2f};
  const auto nn = linear_fusion::averaging(g.points, 2, 2);
  struct given {
    bool maps = true, variances = true, grid = true, weights = true;
    const std::vector<float>* map_values = nullptr;
  };
  auto fused = [&](method m, given in) {
    const auto& p = in.map_values != nullptr ? *in.map_values : maps;
    std::vector<estimate> e(2);
    for (std::size_t b = 0; b < 2; ++b) {
      std::array<double, 2> v{};
      grid::map_moments(g, std::span<const float>(maps).subspan(b * 9, 9), std::span<double>(e[b].mean.data(), 2), v);
      if (in.variances) e[b].covariance = {v[0], 0.0, 0.0, v[1]};
      if (in.maps) e[b].map = std::span<const float>(p).subspan(b * 9, 9);
    }
    const fuse_context c{.num_dims = 2, .grid = in.grid ? &g : nullptr, .nn = in.weights ? &nn : nullptr};
    const auto f = fuse(m, e, c);
    return std::vector<double>{f.position[0], f.position[1], f.covariance[0], f.covariance[1], f.covariance[3]};
  };
  for (const auto m : {method::averaging, method::gaussian_conflation, method::gaussian_conflation_full, method::probability_conflation,
                       method::nn_fusion}) {
    const auto r = reads(m);
    const auto all = fused(m, {});
    // gauss-full reads the covariances, here computed from the maps over the grid.
    const bool maps_read = r.maps || r.covariances, grid_read = r.grid || r.covariances;
    EXPECT_EQ(fused(m, {.maps = maps_read, .variances = r.variances, .grid = grid_read, .weights = r.weights}), all) << to_string(m);
    if (maps_read) {
      EXPECT_NE(fused(m, {.map_values = &other_maps}), all) << to_string(m);
    }
    if (r.variances) {
      EXPECT_NE(fused(m, {.variances = false}), all) << to_string(m);
    }
    if (grid_read) {
      EXPECT_THAT([&] { fused(m, {.grid = false}); }, testing::ThrowsMessage<error>(testing::HasSubstr("grid"))) << to_string(m);
    }
    if (r.weights) {
      EXPECT_THAT([&] { fused(m, {.weights = false}); }, testing::ThrowsMessage<error>(testing::HasSubstr("trained layer")));
    }
  }
}

// The batch rows and the live reports reach the same numbers: an estimate with its full
// covariance given equals one whose covariance gauss-full computes from its map; maps that are
// not adjacent in memory fuse as the same maps stacked.
TEST(fuse, full_covariances_given_or_computed_and_maps_in_place_or_gathered_agree) {
  const auto g = three_by_three();
  const auto& stacked = two_maps;
  const std::vector<float> first(stacked.begin(), stacked.begin() + 9), second(stacked.begin() + 9, stacked.end());
  std::vector<estimate> from_maps(2), given(2), apart(2);
  for (std::size_t b = 0; b < 2; ++b) {
    const auto map = std::span<const float>(stacked).subspan(b * 9, 9);
    grid::mean_and_covariance(g, map, std::span<double>(from_maps[b].mean.data(), 2), std::span<double>(given[b].covariance.data(), 4));
    from_maps[b].map = map;
    for (std::size_t a = 0; a < 2; ++a) from_maps[b].covariance[a * 3] = given[b].covariance[a * 3];
    given[b].mean = from_maps[b].mean;
    given[b].full_covariance = true;
    apart[b] = from_maps[b];
    apart[b].map = b == 0 ? std::span<const float>(first) : std::span<const float>(second);
  }
  const fuse_context c{.num_dims = 2, .grid = &g};
  const auto computed = fuse(method::gaussian_conflation_full, from_maps, c), known = fuse(method::gaussian_conflation_full, given, {});
  // The two moment routines sum in another order: equal to rounding.
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(computed.covariance[i], known.covariance[i], 1e-15) << i;
  for (std::size_t i = 0; i < 2; ++i) EXPECT_NEAR(computed.position[i], known.position[i], 1e-14) << i;
  std::vector<float> in_place(9), gathered(9);
  const auto p = fuse(method::probability_conflation, from_maps, c, in_place), q = fuse(method::probability_conflation, apart, c, gathered);
  EXPECT_EQ(p.position, q.position);
  EXPECT_EQ(in_place, gathered);
  EXPECT_THAT([&] { fuse(method::averaging, {}, c); }, testing::ThrowsMessage<error>(testing::HasSubstr("no estimates")));
}

}  // namespace
}  // namespace csipos::fusion
