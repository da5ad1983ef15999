// SPDX-License-Identifier: MIT
// Post-hoc calibration of stated covariances on rows held back from training (docs/fusion.md,
// "Calibrated covariances"). Scaling every covariance by s divides every squared Mahalanobis
// distance m2 (eval/coverage.h) by s, so the nominal p-ellipse covers the rows with m2 <= s q_p,
// q_p the chi-square quantile of the dimension. The networks' errors are not Gaussian - most fall
// well inside the map's spread, a few far outside it - so no one s makes the 50, 90 and 95 %
// ellipses all hold their shares. A calibration therefore keeps two things, per source (a
// network, a fusion rule over given networks, the tracker):
//  - variance_scale: the one s whose Gaussian comes closest at 50 / 90 / 95 % (minimax): the
//    calibrated covariance, what Gaussian conflation and the tracker weigh by;
//  - level_scales: each level's own s_p, the held-back rows' p-quantile of m2 over q_p (split
//    conformal: on rows drawn like the held-back ones the p-ellipse holds at least p of them):
//    the calibrated p-ellipse, {x : m2_raw(x) <= s_p q_p}, what coverage, the position message
//    and the live page state.
#pragma once

#include "csipos/core/units.h"
#include "csipos/eval/coverage.h"

#include <cstddef>
#include <span>
#include <type_traits>
#include <vector>

namespace csipos::eval {

/// Fewer held-back rows than this fit no calibration: the binomial error of a 95 % share on 50
/// rows is already 3 percentage points.
inline constexpr std::size_t min_calibration_rows = 50;
/// The floor every consumer of a variance applies (core/units.h).
inline constexpr double variance_floor_m2 = min_variance_m2;

/// A fitted (or identity) calibration and how it covered the rows it was fitted on.
struct variance_calibration {
  /// Calibrated covariance = variance_scale x raw covariance; 1: uncalibrated.
  double variance_scale = 1.0;
  /// The calibrated nominal_coverages[k] ellipse is level_scales[k] x the raw covariance's (empty:
  /// uncalibrated, the raw ellipses).
  std::vector<double> level_scales;
  /// Held-back rows it was fitted on; 0: not fitted (too few rows, or none held back).
  std::size_t num_rows = 0;
  /// Share of those rows inside the nominal ellipses (nominal_coverages order): the raw
  /// covariance's, the calibrated covariance's Gaussian ones, and the calibrated ellipses. Empty
  /// when not fitted.
  std::vector<double> raw_covered, gaussian_covered, calibrated_covered;

  bool fitted() const { return num_rows > 0; }
  /// The factors [3] on the calibrated covariance's nominal ellipses that make them the calibrated
  /// ellipses: level_scales / variance_scale (ones when not fitted).
  std::vector<double> ellipse_scales() const;
  bool operator==(const variance_calibration&) const = default;
};

/// The field list of variance_calibration (core/fields.h): a checkpoint's "calibration" section.
template <typename Visitor, typename Calibration>
  requires std::is_same_v<std::remove_const_t<Calibration>, variance_calibration>
void visit_fields(Visitor& v, Calibration& c) {
  v.field("variance_scale", c.variance_scale, {.min = 0, .min_open = true});
  v.field("level_scales", c.level_scales, {.min = 0, .min_open = true, .max_count = nominal_coverages.size()});
  v.field("num_rows", c.num_rows, {});
  v.field("raw_covered", c.raw_covered, {.min = 0, .max = 1});
  v.field("gaussian_covered", c.gaussian_covered, {.min = 0, .max = 1});
  v.field("calibrated_covered", c.calibrated_covered, {.min = 0, .max = 1});
}

/// The largest gap |observed - nominal| over nominal_coverages of the shares of `m2_sorted`
/// (ascending squared Mahalanobis distances of the raw covariances) that variances scaled by
/// `variance_scale` would cover.
double largest_coverage_gap(std::span<const double> m2_sorted, int num_dims, double variance_scale);

/// Fits both on the held-back rows' squared Mahalanobis distances (raw covariances): the
/// variance scale, the smallest s whose largest gap over the nominal levels 50 / 90 / 95 % is
/// least (minimax, so no level is given up for another, and the sharpest such ellipses); and
/// each level's scale, the ceil((n + 1) p)-th smallest distance over q_p. Rows with an infinite
/// distance (a zero variance) stay uncovered at every s. Fewer than min_calibration_rows rows, or
/// a level's quantile that is infinite or zero (more than 1 - p of the rows on a zero variance):
/// the identity, not fitted. A NaN distance is a caller's bug (checked).
variance_calibration fit_variance_calibration(std::span<const double> mahalanobis_squared, int num_dims);
/// The same from estimates, truths and per-axis variances [N, D], each variance floored at
/// variance_floor_m2 first (as calibrate() states them).
variance_calibration fit_variance_calibration(std::span<const double> estimates, std::span<const double> truth,
                                              std::span<const double> variances, int num_dims);

/// Per-axis variances [N, D] in place as the calibration states them: floored at
/// variance_floor_m2, then times its scale. An identity calibration (not fitted) leaves them raw.
void calibrate(const variance_calibration& c, std::span<double> variances);
/// A covariance matrix [D, D] (row-major) in place alike: its diagonal floored, then all of it
/// times the scale (its diagonal is then what calibrate() gives for the per-axis variances).
void calibrate_covariance(const variance_calibration& c, std::span<double> covariance_dd, int num_dims);

}  // namespace csipos::eval
