// SPDX-License-Identifier: MIT
// Minimum-variance targets against a general LP solver (GLPK) as the oracle.
#include "csipos/core/error.h"
#include "csipos/core/rng.h"
#include "csipos/grid/targets.h"

#include <glpk.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace csipos::grid {
namespace {

// GLPK's simplex and our closed forms agree to ~1e-12 m^2; 1e-9 m^2 is far below any real gap.
constexpr double variance_tolerance = 1e-9;
constexpr double position_tolerance = 1e-9;

// The oracle: min sum_k p_k |g_k - x|^2 s.t. G p = y, sum p = 1, p >= 0 (an LP). NaN if infeasible.
double lp_variance(const grid& g, std::span<const double> x, std::span<const double> y) {
  const int d = g.num_dims, k = static_cast<int>(g.size());
  glp_prob* lp = glp_create_prob();
  glp_set_obj_dir(lp, GLP_MIN);
  glp_add_rows(lp, d + 1);
  glp_add_cols(lp, k);
  for (int a = 0; a < d; ++a) glp_set_row_bnds(lp, a + 1, GLP_FX, y[a], y[a]);
  glp_set_row_bnds(lp, d + 1, GLP_FX, 1.0, 1.0);
  std::vector<int> ia{0}, ja{0};
  std::vector<double> ar{0.0};
  for (int j = 0; j < k; ++j) {
    glp_set_col_bnds(lp, j + 1, GLP_LO, 0.0, 0.0);
    double v = 0.0;
    for (int a = 0; a < d; ++a) {
      v += std::pow(g.point(j)[a] - x[a], 2);
      ia.push_back(a + 1), ja.push_back(j + 1), ar.push_back(g.point(j)[a]);
    }
    ia.push_back(d + 1), ja.push_back(j + 1), ar.push_back(1.0);
    glp_set_obj_coef(lp, j + 1, v);
  }
  glp_load_matrix(lp, static_cast<int>(ia.size()) - 1, ia.data(), ja.data(), ar.data());
  glp_smcp parm;
  glp_init_smcp(&parm);
  parm.msg_lev = GLP_MSG_OFF;
  glp_simplex(lp, &parm);
  const double result = glp_get_status(lp) == GLP_OPT ? glp_get_obj_val(lp) : std::nan("");
  glp_delete_prob(lp);
  return result;
}

grid random_irregular(int d, int k, std::uint64_t seed) {
  rng r(seed);
  std::vector<double> pts;
  for (int i = 0; i < k * d; ++i) pts.push_back(r.uniform(0.0, 3.0));
  return make_irregular_grid(pts, d);
}

// PMF checks shared by every case: p >= 0, sum 1, G p = expected.
void expect_valid_pmf(const grid& g, const sparse_pmf& p, std::span<const double> expected,
                      double tolerance = position_tolerance) {
  double sum = 0.0;
  std::vector<double> mean(g.num_dims, 0.0);
  for (int j = 0; j < p.count; ++j) {
    ASSERT_GE(p.weight[j], 0.0);
    sum += p.weight[j];
    for (int a = 0; a < g.num_dims; ++a) mean[a] += p.weight[j] * g.point(p.index[j])[a];
  }
  EXPECT_NEAR(sum, 1.0, 1e-12);
  for (int a = 0; a < g.num_dims; ++a) EXPECT_NEAR(mean[a], expected[a], tolerance);
}

TEST(targets, regular_grid_bilinear_reproduces_x_with_lp_optimal_variance) {
  const double lo[2] = {0.0, 0.0}, hi[2] = {2.5, 3.8};
  const int counts[2] = {6, 7};
  const grid g = make_regular_grid(lo, hi, counts);
  const target_builder b(g, {});
  rng r(1);
  for (int t = 0; t < 50; ++t) {
    const double x[2] = {r.uniform(0, 2.5), r.uniform(0, 3.8)};
    sparse_pmf p;
    ASSERT_EQ(b.target(x, p), target_status::inside);
    EXPECT_LE(p.count, 4);
    expect_valid_pmf(g, p, x);
    EXPECT_NEAR(variance_about(g, p, x), lp_variance(g, x, x), variance_tolerance);
  }
}

TEST(targets, regular_3d_grid_trilinear_is_lp_optimal) {
  const double lo[3] = {0, 0, 0}, hi[3] = {1, 2, 1};
  const int counts[3] = {3, 4, 3};
  const grid g = make_regular_grid(lo, hi, counts);
  const target_builder b(g, {});
  rng r(2);
  for (int t = 0; t < 20; ++t) {
    const double x[3] = {r.uniform(0, 1), r.uniform(0, 2), r.uniform(0, 1)};
    sparse_pmf p;
    ASSERT_EQ(b.target(x, p), target_status::inside);
    EXPECT_LE(p.count, 8);
    expect_valid_pmf(g, p, x);
    EXPECT_NEAR(variance_about(g, p, x), lp_variance(g, x, x), variance_tolerance);
  }
}

class irregular : public testing::TestWithParam<int> {};

TEST_P(irregular, delaunay_barycentric_targets_equal_the_lp_optimum) {
  const int d = GetParam();
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    const grid g = random_irregular(d, d == 2 ? 40 : 30, seed);
    const target_builder b(g, {});
    rng r(100 + seed);
    int inside = 0;
    for (int t = 0; t < 40; ++t) {
      std::vector<double> x(d);
      for (auto& v : x) v = r.uniform(0.5, 2.5);
      sparse_pmf p;
      if (b.target(x, p) != target_status::inside) continue;
      ++inside;
      EXPECT_LE(p.count, d + 1);
      expect_valid_pmf(g, p, x);
      EXPECT_NEAR(variance_about(g, p, x), lp_variance(g, x, x), variance_tolerance) << seed << " " << t;
    }
    EXPECT_GT(inside, 20);
  }
}

TEST_P(irregular, epsilon_targets_are_feasible_and_beat_every_sampled_feasible_point) {
  const int d = GetParam();
  const grid g = random_irregular(d, d == 2 ? 30 : 25, 7);
  const double eps = 0.15;
  const target_builder exact(g, {}), relaxed(g, {.epsilon_m = eps});
  rng r(8);
  int checked = 0, improved = 0;
  for (int t = 0; t < 8; ++t) {
    std::vector<double> x(d);
    for (auto& v : x) v = r.uniform(1.0, 2.0);
    sparse_pmf p0, p;
    if (exact.target(x, p0) != target_status::inside) continue;
    ASSERT_EQ(relaxed.target(x, p), target_status::inside);
    // Feasible: |G p - x| <= eps.
    std::vector<double> y(d, 0.0);
    for (int j = 0; j < p.count; ++j)
      for (int a = 0; a < d; ++a) y[a] += p.weight[j] * g.point(p.index[j])[a];
    double dist = 0.0;
    for (int a = 0; a < d; ++a) dist += (y[a] - x[a]) * (y[a] - x[a]);
    EXPECT_LE(std::sqrt(dist), eps + 1e-9);
    const double ours = variance_about(g, p, x);
    EXPECT_LE(ours, variance_about(g, p0, x) + variance_tolerance);
    ++checked;
    improved += ours < variance_about(g, p0, x) - 1e-6;
    // Optimal for its own mean (the oracle at y), and no sampled feasible mean does better.
    EXPECT_NEAR(ours, lp_variance(g, x, y), 1e-7);
    for (int sample = 0; sample < 60; ++sample) {
      std::vector<double> q(d);
      double len = 0.0;
      for (auto& v : q) {
        v = r.normal();
        len += v * v;
      }
      const double radius = eps * (sample % 3 == 0 ? std::pow(r.uniform(), 1.0 / d) : 1.0);
      for (int a = 0; a < d; ++a) q[a] = x[a] + radius * q[a] / std::sqrt(len);
      const double other = lp_variance(g, x, q);
      if (std::isnan(other)) continue;  // outside the hull
      EXPECT_LE(ours, other + 1e-9) << "sample " << sample;
    }
  }
  EXPECT_GE(checked, 5);
  EXPECT_EQ(improved, checked);  // relaxing the mean by 15 cm always lowers the variance here
}

INSTANTIATE_TEST_SUITE_P(dims, irregular, testing::Values(2, 3));

TEST(targets, epsilon_covering_a_grid_point_gives_a_one_hot_map) {
  const double lo[2] = {0, 0}, hi[2] = {1, 1};
  const int counts[2] = {3, 3};
  const grid g = make_regular_grid(lo, hi, counts);
  const target_builder b(g, {.epsilon_m = 0.1});
  const double x[2] = {0.45, 0.53};  // 0.058 m from the centre point (0.5, 0.5)
  sparse_pmf p;
  b.target(x, p);
  const double c[2] = {0.5, 0.5};
  EXPECT_NEAR(variance_about(g, p, c), 0.0, 1e-12);
}

TEST(targets, outside_hull_points_are_projected_or_rejected_and_counted) {
  const grid g = random_irregular(2, 30, 11);
  const target_builder project(g, {}), reject(g, {.outside = outside_policy::reject});
  const std::vector<double> positions{1.5, 1.5, -5.0, 1.0, 1.2, 9.0};
  std::vector<float> pmfs(3 * g.size());
  std::vector<std::uint8_t> kept(3);
  const auto c = project.targets(positions, pmfs, kept);
  EXPECT_EQ(c.inside + c.projected, 3u);
  EXPECT_EQ(c.projected, 2u);
  // A projected target's mean is the nearest hull point: no grid point is closer to x than it
  // in the outward direction, and it lies on the hull (inside within rounding).
  sparse_pmf p;
  const double far[2] = {-5.0, 1.0};
  project.target(far, p);
  std::vector<double> mean(2, 0.0);
  for (int j = 0; j < p.count; ++j)
    for (int a = 0; a < 2; ++a) mean[a] += p.weight[j] * g.point(p.index[j])[a];
  double nearest_vertex = 1e9;
  for (std::size_t k = 0; k < g.size(); ++k) {
    nearest_vertex = std::min(nearest_vertex, std::hypot(g.point(k)[0] + 5.0, g.point(k)[1] - 1.0));
  }
  EXPECT_LE(std::hypot(mean[0] + 5.0, mean[1] - 1.0), nearest_vertex + 1e-12);
  const auto r = reject.targets(positions, pmfs, kept);
  EXPECT_EQ(r.rejected, 2u);
  EXPECT_EQ(kept, (std::vector<std::uint8_t>{1, 0, 0}));
  for (std::size_t k = 0; k < g.size(); ++k) EXPECT_EQ(pmfs[g.size() + k], 0.0f);
}

TEST(targets, regular_grid_projection_is_the_clamp) {
  const double lo[2] = {0, 0}, hi[2] = {2, 2};
  const int counts[2] = {5, 5};
  const target_builder b(make_regular_grid(lo, hi, counts), {});
  const double x[2] = {2.7, -0.4}, clamped[2] = {2.0, 0.0};
  sparse_pmf p;
  EXPECT_EQ(b.target(x, p), target_status::projected);
  expect_valid_pmf(b.points(), p, clamped);
}

TEST(targets, dense_targets_are_pmfs_whose_mean_is_the_position) {
  const grid g = random_irregular(2, 50, 12);
  const target_builder b(g, {});
  rng r(13);
  std::vector<double> positions;
  for (int i = 0; i < 40; ++i) positions.push_back(r.uniform(1.0, 2.0));
  std::vector<float> pmfs(20 * g.size());
  std::vector<std::uint8_t> kept(20);
  b.targets(positions, pmfs, kept);
  for (int i = 0; i < 20; ++i) {
    if (!kept[i]) continue;
    double x_hat[2];
    expected_location(g, std::span<const float>(pmfs).subspan(i * g.size(), g.size()), x_hat);
    EXPECT_NEAR(x_hat[0], positions[2 * i], 1e-6);  // float PMF storage
    EXPECT_NEAR(x_hat[1], positions[2 * i + 1], 1e-6);
  }
}

TEST(grid, covariance_of_a_two_point_map_has_the_closed_form) {
  const grid g = make_irregular_grid({0, 0, 2, 0, 0, 1}, 2);
  const std::vector<float> p{0.5f, 0.5f, 0.0f};
  double cov[4];
  covariance(g, p, cov);
  // Mean (1, 0); variance along x = 0.5 * 1 + 0.5 * 1 = 1; nothing along y.
  EXPECT_NEAR(cov[0], 1.0, 1e-7);
  EXPECT_NEAR(cov[1], 0.0, 1e-7);
  EXPECT_NEAR(cov[3], 0.0, 1e-7);
}

// Exactly symmetric for any map (a live report's covariance is checked for it): p x_a x_b and
// p x_b x_a, summed apart, would differ in the last bits.
TEST(grid, covariance_is_exactly_symmetric) {
  const double lo[3] = {0.1, -0.3, 0.2}, hi[3] = {3.7, 2.9, 1.3};
  const int counts[3] = {7, 5, 3};
  const grid g = make_regular_grid(lo, hi, counts);
  std::vector<float> p(g.size());
  for (std::size_t k = 0; k < p.size(); ++k) p[k] = static_cast<float>(1 + (k * 7919) % 13) / 7.0f;
  float sum = 0;
  for (const float x : p) sum += x;
  for (auto& x : p) x /= sum;
  double cov[9];
  covariance(g, p, cov);
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) EXPECT_EQ(cov[a * 3 + b], cov[b * 3 + a]) << a << b;
  EXPECT_GT(cov[1] * cov[1] + cov[2] * cov[2] + cov[5] * cov[5], 0.0);  // off-diagonal terms exist
}

TEST(grid, construction_errors_name_the_problem) {
  auto expect_error = [](auto f, const char* text) {
    EXPECT_THAT(f, testing::ThrowsMessage<error>(testing::HasSubstr(text)));
  };
  expect_error([] { make_irregular_grid({0, 0, 1, 1, 2, 2, 3, 3}, 2); }, "all lie on a line");
  expect_error([] { make_irregular_grid({0, 0, 1, 0, 0, 1, 1, 0}, 2); }, "grid point 4 of 4 (counting from 1) duplicates an earlier point: (1, 0)");
  expect_error([] { make_irregular_grid({0, 0, 1, 0}, 2); }, "needs at least 3 points");
  expect_error([] { make_irregular_grid({0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0}, 3); }, "all lie on a plane");
  const double lo[2] = {0, 0}, hi[2] = {1, 1};
  const int bad[2] = {1, 5};
  expect_error([&] { make_regular_grid(lo, hi, bad); }, "axis 0 = 1; must be in [2, 1000]");
  expect_error([] { target_builder(make_irregular_grid({0, 0, 1, 0, 0, 1}, 2), {.epsilon_m = -1}); },
               "epsilon_m = -1");
}

TEST(grid, regular_grid_spans_the_box_exactly) {
  const double lo[2] = {1.6, 1.6}, hi[2] = {4.1, 5.4};
  const int counts[2] = {22, 22};
  const grid g = make_regular_grid(lo, hi, counts);
  EXPECT_EQ(g.size(), 484u);
  EXPECT_EQ(g.point(0)[0], 1.6);
  EXPECT_EQ(g.point(483)[0], 4.1);
  EXPECT_EQ(g.point(483)[1], 5.4);
  EXPECT_EQ(g.point(1)[1], 1.6 + g.spacing_m[1]);  // row-major: y varies fastest
}

}  // namespace
}  // namespace csipos::grid
