// SPDX-License-Identifier: MIT
// From complex feature arrays to the real vectors networks see, Eq. (CSIfeatures):
//   f_hat = [Re vec(R); Im vec(R)],  f = f_hat / ||f_hat||_2
// with vec in row-major order over (m, kappa, tau). The autocorrelations write [Re; Im] into the
// vector themselves (autocorrelation.h, split lags); here are the compact form and the norm.
#pragma once

#include "csipos/core/complex.h"

#include <cstddef>
#include <span>

namespace csipos::features {

/// Number of reals of the compact form of `num_blocks` Hermitian arrays [rows, cols]
/// (rows, cols even): rows * cols per block.
std::size_t compact_size(std::size_t num_blocks, int rows, int cols);

/// Compact form of `num_blocks` consecutive Hermitian arrays r [rows, cols] (R[-a,-b] =
/// conj(R[a,b]) modulo the size): the real parts of one entry of each conjugate pair and of the
/// four self-conjugate entries, then the imaginary parts of the pair representatives. Pair
/// entries are scaled by sqrt(2) so norms and inner products equal those of the full
/// [Re; Im] vector.
void stack_compact(std::span<const cf32> r, std::size_t num_blocks, int rows, int cols,
                   std::span<float> out);

/// Scales v to unit L2 norm. Returns false (and leaves v unchanged) when the norm is 0 or any
/// value is not finite: the caller must flag that sample, never pass it on.
bool normalise(std::span<float> v);

}  // namespace csipos::features
