// SPDX-License-Identifier: MIT
// The left inverse of a partial DFT matrix in closed form: the LS delay transform's operator
// (docs/features.md, "Delay-domain transform", t = pinv(D[Omega, Gamma]) h[Omega]).
#pragma once

#include "csipos/dsp/complex_matrix.h"

#include <span>

namespace csipos::dsp {

/// pinv(D) for D[j, k] = exp(-i 2 pi s_j (first_tap + k) / W), j over the tones s_j of
/// `tone_numbers` (signed, distinct modulo W), k over `num_taps` consecutive taps
/// (num_taps <= number of tones <= W): a [num_taps, tones] matrix, in double.
///
/// The W tones' DFT columns are orthogonal, so D^H D = W I - E^H E, where E is the same matrix on
/// the U = W - J tones left out; the Woodbury identity then needs only a U x U solve:
///   pinv(D) = (1 / W) (D^H + E^H (W I_U - E E^H)^-1 E D^H),
/// with every entry of E E^H and E D^H a sum of W-th roots of unity indexed exactly (integer
/// angles modulo W). For VHT80 (U = 14, 64 taps) the LS operator takes 2-4 ms where an SVD took 9-17 ms, on
/// the start-up path of every command that extracts LS features. When D is ill-conditioned
/// (condition number above 100, where the closed form would lose digits), the result is
/// dsp::pseudo_inverse's (an SVD, with its cut-off for tiny singular values) instead.
complex_matrix partial_dft_pseudo_inverse(std::span<const long> tone_numbers, int fft_size, int first_tap,
                                          int num_taps);

}  // namespace csipos::dsp
