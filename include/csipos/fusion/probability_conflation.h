// SPDX-License-Identifier: MIT
// Probability conflation of B' maps over one grid, Eqs. (probconflation1/2) of the paper
// (Hill's conflation): p_bar_k = prod_b p_k[b] / sum_j prod_b p_j[b], computed in the log domain.
//
// When the product vanishes. Confident maps that disagree have (numerically) no grid point
// where all of them are non-zero; the plain product is then 0 / 0. Each probability is floored
// at `floor` before the logarithm, so the fused map is always a PMF: where the maps overlap the
// floor changes nothing measurable, and where they do not the fused map goes to the point that
// maximises sum_b log max(p_k[b], floor) - the grid point the maps jointly make least unlikely,
// i.e. a compromise between the confident maps rather than NaN. The number of such samples is
// worth reporting (conflation_result::floored).
//
// Tempering (beyond the paper): p_bar_k proportional to prod_b p_k[b]^(1/T). T = 1 is
// conflation; T = B' is the normalised geometric mean; larger T flattens the product, which
// undoes the snapping of the estimate towards grid points that sharp maps produce on a coarse
// grid (docs/fusion.md).
#pragma once

#include <cstddef>
#include <span>

namespace csipos::fusion {

struct conflation_config {
  /// Temperature T > 0 of the product (1: the paper's conflation).
  double temperature = 1.0;
  /// Probability floor before the logarithm, in (0, 1e-3].
  double floor = 1e-30;
};

void validate(const conflation_config& config);

struct conflation_result {
  /// True when no grid point had every map above the floor (the maps are disjoint).
  bool floored = false;
};

/// Fused PMF [K] from maps [B', K] (row-major); num_maps >= 1.
conflation_result conflate_maps(std::span<const float> maps_bk, std::size_t num_maps,
                                const conflation_config& config, std::span<float> fused_k);

}  // namespace csipos::fusion
