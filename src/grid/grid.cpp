// SPDX-License-Identifier: MIT
#include "csipos/grid/grid.h"

#include "csipos/core/check.h"
#include "csipos/core/error.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <set>

namespace csipos::grid {

grid make_regular_grid(std::span<const double> min_m, std::span<const double> max_m,
                       std::span<const int> counts) {
  const int d = static_cast<int>(counts.size());
  if (d != 2 && d != 3) raise("a regular grid needs 2 or 3 dimensions, got {}", d);
  CSIPOS_CHECK(min_m.size() == counts.size() && max_m.size() == counts.size());
  grid g;
  g.num_dims = d;
  for (int a = 0; a < d; ++a) {
    if (counts[a] < 2 || counts[a] > 1000) {
      raise("grid points along axis {} = {}; must be in [2, 1000]", a, counts[a]);
    }
    if (!(min_m[a] < max_m[a]) || !std::isfinite(min_m[a]) || !std::isfinite(max_m[a])) {
      raise("grid extent along axis {} is [{}, {}] m; must be finite with min < max", a, min_m[a], max_m[a]);
    }
    g.shape.push_back(counts[a]);
    g.origin_m.push_back(min_m[a]);
    g.spacing_m.push_back((max_m[a] - min_m[a]) / (counts[a] - 1));
  }
  std::size_t k = 1;
  for (int c : counts) k *= static_cast<std::size_t>(c);
  g.points.reserve(k * d);
  std::vector<int> idx(d, 0);
  for (std::size_t n = 0; n < k; ++n) {
    std::size_t rest = n;
    for (int a = d - 1; a >= 0; --a) {
      idx[a] = static_cast<int>(rest % counts[a]);
      rest /= counts[a];
    }
    for (int a = 0; a < d; ++a) {
      // The last point is exactly max (no accumulated spacing error at the far corner).
      g.points.push_back(idx[a] == counts[a] - 1 ? max_m[a] : min_m[a] + idx[a] * g.spacing_m[a]);
    }
  }
  return g;
}

grid regular_grid_over(std::span<const double> positions, int num_dims, std::span<const int> counts,
                       double margin_m) {
  CSIPOS_CHECK(static_cast<int>(counts.size()) == num_dims);
  if (positions.empty()) raise("cannot fit a grid to zero positions");
  if (!(margin_m >= 0.0) || !std::isfinite(margin_m)) raise("grid margin = {} m; must be finite and >= 0", margin_m);
  for (std::size_t i = 0; i < positions.size(); ++i) {
    if (!std::isfinite(positions[i])) raise("position {} is not finite ({}): no grid spans it", i / static_cast<std::size_t>(num_dims), positions[i]);
  }
  std::vector<double> lo(num_dims, std::numeric_limits<double>::infinity());
  std::vector<double> hi(num_dims, -std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const int a = static_cast<int>(i % num_dims);
    lo[a] = std::min(lo[a], positions[i]);
    hi[a] = std::max(hi[a], positions[i]);
  }
  for (int a = 0; a < num_dims; ++a) {
    lo[a] -= margin_m;
    hi[a] += margin_m;
    if (hi[a] - lo[a] < 1e-6) hi[a] = lo[a] + 1e-3;  // all positions on one line: 1 mm slab
  }
  return make_regular_grid(lo, hi, counts);
}

grid make_irregular_grid(std::vector<double> points, int num_dims) {
  if (num_dims != 2 && num_dims != 3) raise("grid points must have 2 or 3 coordinates, got {}", num_dims);
  const std::size_t d = static_cast<std::size_t>(num_dims);
  if (points.size() % d != 0) raise("grid point list has {} values, not a multiple of {}", points.size(), d);
  const std::size_t k = points.size() / d;
  if (k < d + 1) raise("a {}-D grid needs at least {} points, got {}", d, d + 1, k);
  std::set<std::vector<double>> seen;
  for (std::size_t i = 0; i < k; ++i) {
    std::vector<double> p(points.begin() + i * d, points.begin() + (i + 1) * d);
    for (double v : p) {
      if (!std::isfinite(v)) raise("grid point {} of {} (counting from 1) is not finite", i + 1, k);
    }
    if (!seen.insert(p).second) {
      raise("grid point {} of {} (counting from 1) duplicates an earlier point: ({})", i + 1, k, fmt::join(p, ", "));
    }
  }
  // Degeneracy: the points must span D dimensions (largest triangle / tetrahedron volume > 0,
  // relative to the extent).
  double extent = 0.0;
  for (std::size_t i = 0; i < k; ++i)
    for (std::size_t a = 0; a < d; ++a) extent = std::max(extent, std::abs(points[i * d + a] - points[a]));
  auto at = [&](std::size_t i, std::size_t a) { return points[i * d + a] - points[a]; };
  double best = 0.0;
  std::size_t far = 1;
  for (std::size_t i = 1; i < k; ++i) {
    double r = 0, rf = 0;
    for (std::size_t a = 0; a < d; ++a) {
      r += at(i, a) * at(i, a);
      rf += at(far, a) * at(far, a);
    }
    if (r > rf) far = i;
  }
  for (std::size_t i = 1; i < k; ++i) {
    const double cx = at(far, 1) * (d == 3 ? at(i, 2) : 0) - (d == 3 ? at(far, 2) : 0) * at(i, 1);
    const double cy = (d == 3 ? at(far, 2) * at(i, 0) - at(far, 0) * at(i, 2) : 0);
    const double cz = at(far, 0) * at(i, 1) - at(far, 1) * at(i, 0);
    if (d == 2) {
      best = std::max(best, std::abs(cz));
    } else {
      // Coplanarity needs a third point: test the triple product against every point.
      for (std::size_t j = 1; j < k; ++j) {
        best = std::max(best, std::abs(cx * at(j, 0) + cy * at(j, 1) + cz * at(j, 2)));
      }
    }
  }
  const double scale = std::pow(extent, static_cast<double>(d));
  if (!(best > 1e-9 * scale)) {
    raise("grid points are degenerate: all lie on a {}", d == 2 ? "line" : "plane");
  }
  grid g;
  g.num_dims = num_dims;
  g.points = std::move(points);
  return g;
}

void expected_location(const grid& g, std::span<const float> pmf, std::span<double> x_hat) {
  CSIPOS_CHECK_EQ(pmf.size(), g.size());
  CSIPOS_CHECK_EQ(x_hat.size(), static_cast<std::size_t>(g.num_dims));
  std::fill(x_hat.begin(), x_hat.end(), 0.0);
  for (std::size_t k = 0; k < pmf.size(); ++k) {
    for (int a = 0; a < g.num_dims; ++a) x_hat[a] += pmf[k] * g.points[k * g.num_dims + a];
  }
}

void mean_and_covariance(const grid& g, std::span<const float> pmf, std::span<double> mean, std::span<double> cov) {
  const std::size_t d = static_cast<std::size_t>(g.num_dims);
  CSIPOS_CHECK_EQ(cov.size(), d * d);
  CSIPOS_CHECK(d >= 1 && d <= 3);
  expected_location(g, pmf, mean);
  std::fill(cov.begin(), cov.end(), 0.0);
  for (std::size_t k = 0; k < pmf.size(); ++k) {
    for (std::size_t a = 0; a < d; ++a)
      for (std::size_t b = a; b < d; ++b)
        cov[a * d + b] += pmf[k] * (g.points[k * d + a] - mean[a]) * (g.points[k * d + b] - mean[b]);
  }
  // The lower triangle is the upper one: exactly symmetric (summed separately, p x_a x_b and
  // p x_b x_a round differently, and a report's covariance must be symmetric).
  for (std::size_t a = 0; a < d; ++a)
    for (std::size_t b = 0; b < a; ++b) cov[a * d + b] = cov[b * d + a];
}

void covariance(const grid& g, std::span<const float> pmf, std::span<double> cov) {
  std::array<double, 3> mean{};  // D <= 3: no allocation per map
  mean_and_covariance(g, pmf, std::span<double>(mean.data(), static_cast<std::size_t>(g.num_dims)), cov);
}

void map_moments(const grid& g, std::span<const float> pmf, std::span<double> x_hat, std::span<double> variance) {
  const auto d = static_cast<std::size_t>(g.num_dims);
  CSIPOS_CHECK(x_hat.size() == d && variance.size() == d && d <= 3);
  std::array<double, 9> cov{};
  mean_and_covariance(g, pmf, x_hat, std::span<double>(cov.data(), d * d));
  for (std::size_t j = 0; j < d; ++j) variance[j] = cov[j * d + j];
}

}  // namespace csipos::grid
