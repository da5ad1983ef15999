// SPDX-License-Identifier: MIT
// Complex sample types used across csipos.
#pragma once

#include <complex>

namespace csipos {

/// Single-precision complex sample: CSI, features, DFT data.
using cf32 = std::complex<float>;
/// Double-precision complex value: geometry-derived phases, matrix factorisations.
using cf64 = std::complex<double>;

}  // namespace csipos
