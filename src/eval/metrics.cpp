// SPDX-License-Identifier: MIT
#include "csipos/eval/metrics.h"

#include "csipos/core/check.h"

#include <algorithm>
#include <cmath>

namespace csipos::eval {

std::vector<double> distance_errors(std::span<const double> estimates, std::span<const double> truth,
                                    int num_dims) {
  CSIPOS_CHECK_EQ(estimates.size(), truth.size());
  CSIPOS_CHECK(num_dims == 2 || num_dims == 3);
  const auto d = static_cast<std::size_t>(num_dims);
  std::vector<double> out(estimates.size() / d);
  for (std::size_t i = 0; i < out.size(); ++i) {
    // sqrt of the sum of squares, as NumPy's norm (bit for bit); where the squares overflow (an
    // absurd but finite estimate: 1e200 m off is 1.4e200 m away, not inf) hypot, which scales.
    const double dx = estimates[i * d] - truth[i * d], dy = estimates[i * d + 1] - truth[i * d + 1];
    const double dz = d == 3 ? estimates[i * d + 2] - truth[i * d + 2] : 0.0;
    const double squares = dx * dx + dy * dy + dz * dz;
    out[i] = std::isinf(squares) ? (d == 3 ? std::hypot(dx, dy, dz) : std::hypot(dx, dy)) : std::sqrt(squares);
  }
  return out;
}

double quantile(std::vector<double> v, double q) {
  CSIPOS_CHECK(!v.empty() && q >= 0.0 && q <= 1.0);
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  // At a sample itself that sample, whatever lies beyond it (0 x inf would be NaN).
  const double frac = pos - static_cast<double>(lo);
  if (frac == 0.0 || v[lo] == v[hi]) return v[lo];  // equal neighbours: also inf and inf (inf - inf is NaN)
  return v[lo] + frac * (v[hi] - v[lo]);
}

error_summary summarise(std::span<const double> errors) {
  error_summary s;
  s.n = errors.size();
  if (errors.empty()) return s;
  long double sum = 0.0L;  // wide: a few errors near the double range do not overflow the sum
  for (double e : errors) sum += e;
  s.mean_m = static_cast<double>(sum / static_cast<long double>(errors.size()));
  const std::vector<double> v(errors.begin(), errors.end());
  s.median_m = quantile(v, 0.5);
  s.p95_m = quantile(v, 0.95);
  return s;
}

std::vector<std::pair<double, double>> error_cdf(std::span<const double> errors, std::size_t num_points) {
  std::vector<double> v(errors.begin(), errors.end());
  std::sort(v.begin(), v.end());
  std::vector<std::pair<double, double>> out;
  if (v.empty() || num_points < 2) return out;
  for (std::size_t i = 0; i < num_points; ++i) {
    const double e = v.back() * static_cast<double>(i) / static_cast<double>(num_points - 1);
    const auto below = std::upper_bound(v.begin(), v.end(), e) - v.begin();
    out.emplace_back(e, static_cast<double>(below) / static_cast<double>(v.size()));
  }
  return out;
}

}  // namespace csipos::eval
