// SPDX-License-Identifier: MIT
#include "csipos/eval/variance_calibration.h"

#include "csipos/core/check.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace csipos::eval {

namespace {

std::array<double, nominal_coverages.size()> radii2(int num_dims) {
  std::array<double, nominal_coverages.size()> r{};
  for (std::size_t k = 0; k < r.size(); ++k) r[k] = chi_square_quantile(nominal_coverages[k], num_dims);
  return r;
}

// Each level's sorted distances over its quantile, m2 / q_p: a row is inside the p-ellipse of
// variances scaled by s when m2 / q_p <= s. Compared so, a candidate scale m2_i / q_p counts row
// i itself exactly (s q_p >= m2_i could round the other way).
using level_ratios = std::array<std::vector<double>, nominal_coverages.size()>;
level_ratios ratios_of(std::span<const double> m2_sorted, const std::array<double, 3>& r2) {
  level_ratios out;
  for (std::size_t k = 0; k < r2.size(); ++k) {
    out[k].resize(m2_sorted.size());
    for (std::size_t i = 0; i < m2_sorted.size(); ++i) out[k][i] = m2_sorted[i] / r2[k];
  }
  return out;
}

// Shares of the rows inside each nominal ellipse with variances scaled by s.
std::vector<double> covered(const level_ratios& ratios, double s) {
  std::vector<double> out(ratios.size());
  for (std::size_t k = 0; k < ratios.size(); ++k) {
    const auto& r = ratios[k];
    out[k] = static_cast<double>(std::upper_bound(r.begin(), r.end(), s) - r.begin()) / static_cast<double>(r.size());
  }
  return out;
}

double gap(const level_ratios& ratios, double s) {
  const auto c = covered(ratios, s);
  double g = 0.0;
  for (std::size_t k = 0; k < c.size(); ++k) g = std::max(g, std::abs(c[k] - nominal_coverages[k]));
  return g;
}

}  // namespace

double largest_coverage_gap(std::span<const double> m2_sorted, int num_dims, double variance_scale) {
  CSIPOS_CHECK(std::is_sorted(m2_sorted.begin(), m2_sorted.end()));
  if (m2_sorted.empty()) return 0.0;
  return gap(ratios_of(m2_sorted, radii2(num_dims)), variance_scale);
}

variance_calibration fit_variance_calibration(std::span<const double> mahalanobis_squared, int num_dims) {
  std::vector<double> m2(mahalanobis_squared.begin(), mahalanobis_squared.end());
  CSIPOS_CHECK(std::none_of(m2.begin(), m2.end(), [](double m) { return std::isnan(m); }));
  std::sort(m2.begin(), m2.end());
  variance_calibration c;
  if (m2.size() < min_calibration_rows || !std::isfinite(m2.front())) return c;
  const auto r2 = radii2(num_dims);
  const auto ratios = ratios_of(m2, r2);
  // Each level's coverage steps up where s q_p passes a distance: the gap is a step function of s
  // whose steps sit at m2_i / q_p, so its least value is taken at one of them (ascending: the
  // first one found is the smallest such s).
  std::vector<double> candidates;
  candidates.reserve(m2.size() * r2.size());
  for (const auto& r : ratios) {
    for (const double x : r) {
      if (std::isfinite(x) && x > 0) candidates.push_back(x);
    }
  }
  if (candidates.empty()) return c;  // every truth exactly on its estimate: nothing to scale
  std::sort(candidates.begin(), candidates.end());
  double best_s = candidates.front(), best_gap = gap(ratios, best_s);
  for (const double s : candidates) {
    const double g = gap(ratios, s);
    if (g < best_gap) best_gap = g, best_s = s;
  }
  // Split conformal: the ceil((n + 1) p)-th smallest of n exchangeable distances is exceeded by
  // a new one with probability at most 1 - p.
  std::vector<double> levels(r2.size());
  const auto n = static_cast<double>(m2.size());
  for (std::size_t k = 0; k < r2.size(); ++k) {
    const auto rank = std::min(m2.size(), static_cast<std::size_t>(std::ceil((n + 1) * nominal_coverages[k])));
    levels[k] = ratios[k][rank - 1];
    if (!std::isfinite(levels[k]) || !(levels[k] > 0)) return c;
  }
  c.variance_scale = best_s;
  c.level_scales = levels;
  c.num_rows = m2.size();
  c.raw_covered = covered(ratios, 1.0);
  c.gaussian_covered = covered(ratios, best_s);
  c.calibrated_covered.resize(r2.size());
  for (std::size_t k = 0; k < r2.size(); ++k) {
    const auto& r = ratios[k];
    c.calibrated_covered[k] = static_cast<double>(std::upper_bound(r.begin(), r.end(), levels[k]) - r.begin()) / n;
  }
  return c;
}

variance_calibration fit_variance_calibration(std::span<const double> estimates, std::span<const double> truth,
                                              std::span<const double> variances, int num_dims) {
  std::vector<double> floored(variances.begin(), variances.end());
  for (double& v : floored) v = std::max(v, variance_floor_m2);
  return fit_variance_calibration(mahalanobis_squared(estimates, truth, floored, num_dims), num_dims);
}

void calibrate_covariance(const variance_calibration& c, std::span<double> covariance_dd, int num_dims) {
  if (!c.fitted()) return;
  const auto d = static_cast<std::size_t>(num_dims);
  CSIPOS_CHECK_EQ(covariance_dd.size(), d * d);
  for (std::size_t a = 0; a < d; ++a) covariance_dd[a * d + a] = std::max(covariance_dd[a * d + a], variance_floor_m2);
  for (double& v : covariance_dd) v *= c.variance_scale;
}

std::vector<double> variance_calibration::ellipse_scales() const {
  std::vector<double> out(nominal_coverages.size(), 1.0);
  if (level_scales.size() != out.size()) return out;
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = level_scales[k] / variance_scale;
  return out;
}

void calibrate(const variance_calibration& c, std::span<double> variances) {
  if (!c.fitted()) return;
  for (double& v : variances) v = c.variance_scale * std::max(v, variance_floor_m2);
}

}  // namespace csipos::eval
