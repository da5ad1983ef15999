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

// Shares of the sorted distances inside each nominal ellipse with variances scaled by s.
std::vector<double> covered(std::span<const double> m2_sorted, const std::array<double, 3>& r2, double s) {
  std::vector<double> out(r2.size());
  const auto n = static_cast<double>(m2_sorted.size());
  for (std::size_t k = 0; k < r2.size(); ++k) {
    out[k] = static_cast<double>(std::upper_bound(m2_sorted.begin(), m2_sorted.end(), s * r2[k]) - m2_sorted.begin()) / n;
  }
  return out;
}

double gap(std::span<const double> m2_sorted, const std::array<double, 3>& r2, double s) {
  const auto c = covered(m2_sorted, r2, s);
  double g = 0.0;
  for (std::size_t k = 0; k < c.size(); ++k) g = std::max(g, std::abs(c[k] - nominal_coverages[k]));
  return g;
}

}  // namespace

double largest_coverage_gap(std::span<const double> m2_sorted, int num_dims, double variance_scale) {
  CSIPOS_CHECK(std::is_sorted(m2_sorted.begin(), m2_sorted.end()));
  if (m2_sorted.empty()) return 0.0;
  return gap(m2_sorted, radii2(num_dims), variance_scale);
}

variance_calibration fit_variance_calibration(std::span<const double> mahalanobis_squared, int num_dims) {
  std::vector<double> m2(mahalanobis_squared.begin(), mahalanobis_squared.end());
  std::sort(m2.begin(), m2.end());
  variance_calibration c;
  if (m2.size() < min_calibration_rows || !std::isfinite(m2.front())) return c;
  const auto r2 = radii2(num_dims);
  // Each level's coverage steps up where s q_p passes a distance: the gap is a step function of s
  // whose steps sit at m2_i / q_p, so its least value is taken at one of them (ascending: the
  // first one found is the smallest such s).
  std::vector<double> candidates;
  candidates.reserve(m2.size() * r2.size());
  for (const double m : m2) {
    if (!std::isfinite(m)) break;
    for (const double r : r2) {
      if (m > 0) candidates.push_back(m / r);
    }
  }
  if (candidates.empty()) return c;  // every truth exactly on its estimate: nothing to scale
  std::sort(candidates.begin(), candidates.end());
  double best_s = candidates.front(), best_gap = gap(m2, r2, best_s);
  for (const double s : candidates) {
    const double g = gap(m2, r2, s);
    if (g < best_gap) best_gap = g, best_s = s;
  }
  // Split conformal: the ceil((n + 1) p)-th smallest of n exchangeable distances is exceeded by
  // a new one with probability at most 1 - p.
  std::vector<double> levels(r2.size());
  const auto n = static_cast<double>(m2.size());
  for (std::size_t k = 0; k < r2.size(); ++k) {
    const auto rank = std::min(m2.size(), static_cast<std::size_t>(std::ceil((n + 1) * nominal_coverages[k])));
    levels[k] = m2[rank - 1] / r2[k];
    if (!std::isfinite(levels[k]) || !(levels[k] > 0)) return c;
  }
  c.variance_scale = best_s;
  c.level_scales = levels;
  c.num_rows = m2.size();
  c.raw_covered = covered(m2, r2, 1.0);
  c.gaussian_covered = covered(m2, r2, best_s);
  c.calibrated_covered.resize(r2.size());
  for (std::size_t k = 0; k < r2.size(); ++k) {
    c.calibrated_covered[k] = static_cast<double>(std::upper_bound(m2.begin(), m2.end(), levels[k] * r2[k]) - m2.begin()) / n;
  }
  return c;
}

std::vector<double> variance_calibration::ellipse_scales() const {
  std::vector<double> out(nominal_coverages.size(), 1.0);
  if (level_scales.size() != out.size()) return out;
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = level_scales[k] / variance_scale;
  return out;
}

void calibrate(const variance_calibration& c, std::span<double> variances) {
  for (double& v : variances) v *= c.variance_scale;
}

}  // namespace csipos::eval
