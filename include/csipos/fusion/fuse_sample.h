// SPDX-License-Identifier: MIT
// Where the fusion rules meet the maps: one sample's B' maps with their moments -> the fused
// position and per-axis variance, for every rule of section IV. Used by the prediction-file
// fusion (pipeline/prediction_fusion.h) and the deployed locator (model/locator.h).
#pragma once

#include "csipos/fusion/linear_fusion.h"
#include "csipos/fusion/probability_conflation.h"
#include "csipos/fusion/transfer.h"
#include "csipos/grid/grid.h"

#include <span>

namespace csipos::fusion {

struct fuse_options {
  fusion::method method = fusion::method::gaussian_conflation;
  conflation_config conflation;
  /// Gaussian conflation's variance floor [m^2] (fusion/gaussian_conflation.h).
  double variance_floor_m2 = 1e-6;
};

/// One sample: B' maps over `g` with their means [B', D] and per-axis variances [B', D], and the
/// maps themselves stacked [B', K] -> fused position x [D] and per-axis variance [D].
/// Probability conflation also writes the fused map to `fused_map` [K] and returns whether the
/// floor rule decided it (disjoint maps); the other methods leave `fused_map` alone. `nn` is
/// required for nn_fusion. The one place the fusion rules meet the maps' moments: used by
/// pipeline::fuse_predictions (files) and model::locator (deployed).
bool fuse_sample(const fuse_options& options, const grid::grid& g, std::span<const double> means,
                 std::span<const double> variances, std::span<const float> maps, const linear_fusion* nn,
                 std::span<double> x, std::span<double> variance, std::span<float> fused_map);

/// What fuse_sample reads for a rule besides the means: the maps and their grid (prob,
/// gauss-full, nn), the per-axis variances (avg, gauss). A caller with only some of them checks
/// here which it must have.
bool reads_maps(method m);
bool reads_variances(method m);

}  // namespace csipos::fusion
