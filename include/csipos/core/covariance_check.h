// SPDX-License-Identifier: MIT
// Whether a D x D matrix can be a covariance: what a report, an NN-fusion layer's residual
// covariance and Python's fuse() arguments are checked against before anything fuses them.
#pragma once

#include <span>

namespace csipos {

/// Symmetric to rounding: |c_ij - c_ji| <= 1e-9 (|c_ii| + |c_jj|) + slack_m2 + 1e-300 for every
/// pair (slack_m2 as for positive_semidefinite below).
bool symmetric(std::span<const double> c, int d, double slack_m2 = 0.0);

/// The rounding a covariance computed from a float32 map as E[x x^T] - mu mu^T may carry [m^2]:
/// float32 keeps 24 bits (6e-8 relative) of E|x|^2 ~ 1 + |mu|^2, summed over the cells; 1e-6
/// (1 + |mu|^2) holds it with a margin. So a sharp map's variance of -3.6e-7 m^2 at |mu| = 5 m is
/// rounding, and -1e-3 m^2 is not.
double moment_rounding_m2(std::span<const double> mean_m);

/// Positive semi-definite to rounding, c [d, d] row-major symmetric, finite: every diagonal entry
/// >= -slack_m2, and Cholesky of c + (slack_m2 + 1e-9 tr(c)) I has every pivot > 0. A map on
/// one grid point has c = 0 and a map on a line of points a singular c; both are valid (the
/// fusion floors and regularises them), and so is a tiny negative eigenvalue from rounding.
/// slack_m2: moment_rounding_m2 of the mean for moments of a map; 0 for a matrix fitted in
/// double precision. d <= 3.
bool positive_semidefinite(std::span<const double> c, int d, double slack_m2 = 0.0);

}  // namespace csipos
