// SPDX-License-Identifier: MIT
// Conventional baseline features (docs/features.md, "Beamspace baseline"; after Lei et al. / channel charting):
// beamspace-delay magnitudes |Y_m| with Y_m = F_MR T_m, F_MR the unitary MR-point DFT over the
// receive antennas. Real, MR x C per TX antenna.
#pragma once

#include "csipos/core/complex.h"

#include <span>

namespace csipos::features {

/// taps T_m [MR, C] -> out |F_MR T_m| [MR, C].
void beamspace_magnitude(std::span<const cf32> taps, int num_rx, int num_taps,
                         std::span<float> out);

}  // namespace csipos::features
