// SPDX-License-Identifier: MIT
// Reals each fusion method moves from the APs to the central processor per sample (the paper's
// remarks in section IV): K B' for probability conflation and NN fusion (whole maps), 2 D B'
// for Gaussian conflation (mean and variance per axis), (D + D(D+1)/2) B' for its full-covariance
// form (mean and covariance matrix), D B' for averaging (means only), and
// the stacked feature length sum F for "1 NN, stacked features" (features travel, one net).
#pragma once

#include "csipos/fusion/method.h"

#include <cstddef>

namespace csipos::fusion {

/// Reals per sample sent to the central processor.
std::size_t transfer_reals(method m, std::size_t num_grid_points, std::size_t num_maps, int num_dims);

}  // namespace csipos::fusion
