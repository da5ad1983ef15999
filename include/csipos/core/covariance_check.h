// SPDX-License-Identifier: MIT
// Whether a D x D matrix can be a covariance: what a report, an NN-fusion layer's residual
// covariance and Python's fuse() arguments are checked against before anything fuses them.
#pragma once

#include <span>

namespace csipos {

/// Symmetric to rounding: |c_ij - c_ji| <= 1e-9 (|c_ii| + |c_jj|) + 1e-300 for every pair.
bool symmetric(std::span<const double> c, int d);

/// Positive semi-definite to rounding, c [d, d] row-major symmetric, finite: Cholesky of
/// c + 1e-9 tr(c) I has every pivot > 0. A map on one grid point has c = 0 and a map on a line
/// of points a singular c; both are valid (the fusion floors and regularises them), and so is a
/// tiny negative eigenvalue from rounding. d <= 3.
bool positive_semidefinite(std::span<const double> c, int d);

}  // namespace csipos
