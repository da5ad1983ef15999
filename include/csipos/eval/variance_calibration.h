// SPDX-License-Identifier: MIT
// Post-hoc calibration of stated covariances on rows held back from training (docs/fusion.md,
// "Calibrated covariances"): the calibrated covariance of an estimate is s times the raw one, s
// fitted so that the nominal 50 / 90 / 95 % ellipses hold those shares of the held-back truths.
// One scalar per source (a network, a fusion rule over given networks, the tracker), fitted on
// the squared Mahalanobis distances of the raw covariances (eval/coverage.h): scaling every
// covariance by s divides every distance by s, so coverage at level p is the share of rows with
// m2 <= s q_p, q_p the chi-square quantile of the dimension.
#pragma once

#include "csipos/eval/coverage.h"

#include <cstddef>
#include <span>
#include <type_traits>
#include <vector>

namespace csipos::eval {

/// Fewer held-back rows than this fit no calibration: the binomial error of a 95 % share on 50
/// rows is already 3 percentage points.
inline constexpr std::size_t min_calibration_rows = 50;

/// A fitted (or identity) calibration and how it covered the rows it was fitted on.
struct variance_calibration {
  /// Calibrated covariance = variance_scale x raw covariance; 1: uncalibrated.
  double variance_scale = 1.0;
  /// Held-back rows it was fitted on; 0: not fitted (too few rows, or none held back).
  std::size_t num_rows = 0;
  /// Share of those rows inside the nominal ellipses (nominal_coverages order), with the raw and
  /// with the calibrated covariances.
  /// Empty when not fitted.
  std::vector<double> raw_covered, calibrated_covered;

  bool fitted() const { return num_rows > 0; }
  bool operator==(const variance_calibration&) const = default;
};

/// The field list of variance_calibration (core/fields.h): a checkpoint's "calibration" section.
template <typename Visitor, typename Calibration>
  requires std::is_same_v<std::remove_const_t<Calibration>, variance_calibration>
void visit_fields(Visitor& v, Calibration& c) {
  v.field("variance_scale", c.variance_scale, {.min = 0, .min_open = true});
  v.field("num_rows", c.num_rows, {});
  v.field("raw_covered", c.raw_covered, {.min = 0, .max = 1});
  v.field("calibrated_covered", c.calibrated_covered, {.min = 0, .max = 1});
}

/// The largest gap |observed - nominal| over nominal_coverages of the shares of `m2_sorted`
/// (ascending squared Mahalanobis distances of the raw covariances) that variances scaled by
/// `variance_scale` would cover.
double largest_coverage_gap(std::span<const double> m2_sorted, int num_dims, double variance_scale);

/// Fits the scale on the held-back rows' squared Mahalanobis distances (raw covariances): the
/// smallest s whose largest gap over the nominal levels 50 / 90 / 95 % is least (minimax, so no
/// level is given up for another, and the sharpest such ellipses). Rows with an infinite
/// distance (a zero variance) stay uncovered at every s. Fewer than min_calibration_rows rows, or
/// none with a finite distance: the identity, not fitted.
variance_calibration fit_variance_calibration(std::span<const double> mahalanobis_squared, int num_dims);

/// Multiplies variances (or covariance matrices) in place by the calibration's scale.
void calibrate(const variance_calibration& c, std::span<double> variances);

}  // namespace csipos::eval
