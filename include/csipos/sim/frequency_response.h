// SPDX-License-Identifier: MIT
// Frequency response of a set of rays on the OFDM grid:
//   H[i, n, m] = sum_p a_p[n,m] exp(j phi_p) exp(-j 2 pi f_i d_p[n,m] / c)
// for trained tones i (f_i = carrier + (i - W/2) * spacing); untrained tones are 0.
#pragma once

#include "csipos/core/complex.h"
#include "csipos/core/ofdm_numerology.h"
#include "csipos/sim/ray.h"

#include <span>

namespace csipos::sim {

/// Writes H into `csi` [num_subcarriers, num_rx, num_tx] (overwrites it); `rays` has
/// num_rx * num_tx antenna pairs. The phase over tones is advanced by exact
/// rotations in blocks of 8 tones from a double-precision start, so float round-off stays
/// ~1e-6 of the response.
void synthesize_frequency_response(const ray_set& rays, const ofdm_numerology& numerology,
                                   int num_rx, int num_tx, std::span<cf32> csi);

}  // namespace csipos::sim
