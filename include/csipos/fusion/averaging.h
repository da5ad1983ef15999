// SPDX-License-Identifier: MIT
// Unweighted averaging of B' position estimates, Eq. (simpleaveraging):
//   x_hat = (1/B') sum_b G p[b] = (1/B') sum_b mu_b.
// The baseline fusion rule; Gaussian conflation with equal variances reduces to it.
#pragma once

#include <span>

namespace csipos::fusion {

/// x_hat [D] from the maps' means mu [B', D] (row-major).
void average_means(std::span<const double> means_bd, int num_dims, std::span<double> x_hat_d);

}  // namespace csipos::fusion
