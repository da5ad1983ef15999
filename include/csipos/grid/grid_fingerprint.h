// SPDX-License-Identifier: MIT
// A grid's identity: what an agent's reports carry (live/report_message.h, grid_id) and the
// fusion service compares with the grid it fuses maps on, so maps of another room's grid (or of
// other --grid options) are refused even when their cell count matches.
#pragma once

#include "csipos/grid/grid.h"

#include <cstdint>
#include <span>

namespace csipos::grid {

/// FNV-1a (core/fnv1a.h) over D and the points [K, D] as little-endian float64: equal exactly
/// when the dimensions and every coordinate are bit for bit equal (a grid read back from a
/// checkpoint, a predictions file or NN-fusion weights keeps it). Never 0, which reports use for
/// "no one grid".
std::uint64_t grid_fingerprint(int num_dims, std::span<const double> points_m);
inline std::uint64_t grid_fingerprint(const grid& g) { return grid_fingerprint(g.num_dims, g.points); }

}  // namespace csipos::grid
