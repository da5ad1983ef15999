// SPDX-License-Identifier: MIT
// One fusion step (section IV): one sample's B' estimates - each a mean, its covariance and, when
// it travelled, its map - fused by one rule into one position and covariance. The batch path
// (pipeline/prediction_fusion.h), the deployed locator (model/locator.h), the live service
// (live/position_fix.h), the experiment and Python all call fuse(); it is the one place the
// rules are told apart to be run. What a rule reads is fusion::reads (fusion/method.h).
#pragma once

#include "csipos/fusion/gaussian_conflation.h"
#include "csipos/fusion/linear_fusion.h"
#include "csipos/fusion/method.h"
#include "csipos/fusion/probability_conflation.h"
#include "csipos/grid/grid.h"

#include <array>
#include <span>

namespace csipos::fusion {

/// One (AP, TX) network's conclusion about one sample.
struct estimate {
  /// Expected location [D] (Eq. expectedlocation) [m].
  std::array<double, 3> mean{};
  /// Covariance [D, D] row-major (Eq. covariancematrix) [m^2]. A source with per-axis variances
  /// only (a prediction file) fills the diagonal and leaves full_covariance false.
  std::array<double, 9> covariance{};
  /// Whether the off-diagonal terms are known; gauss-full otherwise computes the covariance
  /// from the map over fuse_context::grid.
  bool full_covariance = false;
  /// The calibration of the map's covariance (eval/variance_calibration.h): gauss-full multiplies
  /// the covariance it computes from the map by this, as `covariance` already is.
  double map_covariance_scale = 1.0;
  /// The map [K] over the context's grid (prob, gauss-full without full_covariance) or the NN
  /// layer's grid (nn); empty when only the moments travelled. Maps of consecutive estimates
  /// that lie one after the other in memory are read in place; others are gathered first.
  std::span<const float> map;
};

/// What a rule needs besides the estimates (fusion::reads says which rule needs what).
struct fuse_context {
  /// D, 2 or 3.
  int num_dims = 2;
  /// The maps' grid: prob, and gauss-full for estimates without full_covariance.
  const grid::grid* grid = nullptr;
  /// NN fusion's trained layer; the estimates come in its slot order, all B' of them.
  const linear_fusion* nn = nullptr;
  /// The layer's error covariance [D, D] on held-out rows: an NN fix's covariance, which the
  /// linear layer itself does not give (empty: zero).
  std::span<const double> nn_covariance;
  /// Probability conflation's temperature and floor.
  conflation_config conflation;
  /// Gaussian conflation's variance floor [m^2] (fusion/gaussian_conflation.h): the one default
  /// every caller shares.
  double variance_floor_m2 = default_variance_floor_m2;
};

struct fused_estimate {
  /// Fused position [D] [m] and covariance [D, D] row-major [m^2]: per-axis (diagonal) for
  /// averaging, Gaussian and probability conflation; full for gauss-full and NN fusion.
  std::array<double, 3> position{};
  std::array<double, 9> covariance{};
  /// The rule that made it.
  method rule = method::averaging;
  /// Probability conflation: the maps were disjoint and the floor rule decided.
  bool floored = false;
};

/// Fuses B' >= 1 estimates of one sample with `rule`. A rule that gives a map (gives_map:
/// probability conflation) also writes the fused map [K] to `fused_map` when it is given. Throws csipos::error when the rule's inputs
/// are missing (a map, the grid, the layer) or of the wrong size.
fused_estimate fuse(method rule, std::span<const estimate> estimates, const fuse_context& context,
                    std::span<float> fused_map = {});

/// The per-axis variances [D] of a fused estimate: its covariance's diagonal.
void diagonal(const fused_estimate& f, int num_dims, std::span<double> variance_d);

}  // namespace csipos::fusion
