// SPDX-License-Identifier: MIT
// From one packet's reports to one position (issue 15): the fusion service's step between the
// aligner and the tracker, and the message it publishes on csipos/v1/<site>/positions/<device>.
//
// The rules that need only each map's moments run here - averaging, Gaussian conflation
// (per-axis) and its full-covariance form - which is what the paper's central processor
// receives: D + D (D + 1) / 2 reals per (AP, TX) map instead of the map (fusion/transfer.h);
// and probability conflation, on the maps themselves when the reports carry them.
// The position equals `csipos fuse` on the same maps to rounding (tests/integration).
#pragma once

#include "csipos/fusion/transfer.h"
#include "csipos/grid/grid.h"
#include "csipos/live/report_aligner.h"

#include <array>
#include <string>
#include <vector>

namespace csipos::live {

struct position_fix {
  std::string site, device;
  std::uint32_t sequence = 0;
  /// Capture time of the packet [s since the epoch].
  double time_s = 0.0;
  int dims = 2;
  /// Fused position [D] and covariance [D, D] (row-major) - after the tracker when tracked.
  std::array<double, 3> position{};
  std::array<double, 9> covariance{};
  /// The fusion's own fix before tracking [D] (equal to position when not tracked).
  std::array<double, 3> fused{};
  bool tracked = false;
  /// The APs whose reports went in, and the expected ones that were missing.
  std::vector<std::string> aps, missing_aps;
  /// (AP, TX) maps fused.
  int num_maps = 0;
};

/// Whether the service can run `m` on reports' moments (averaging and both Gaussian conflations).
bool fuses_from_moments(fusion::method m);
/// Whether `m` fuses the maps themselves (probability conflation): the reports must carry maps
/// (`csipos agent --maps`) on the grid the service is given.
bool fuses_from_maps(fusion::method m);

/// Fuses every (AP, TX) estimate of `set` with `m`: from the moments (fuses_from_moments(m)), or
/// from the maps on `g` (fuses_from_maps(m); every estimate's map must have g's K points).
/// Throws when `m` is neither, when the reports disagree on dims, or a map is missing or of
/// another size. Gaussian conflation floors variances at variance_floor_m2.
position_fix fuse_set(const aligned_set& set, fusion::method m, double variance_floor_m2, const grid::grid* g = nullptr);

/// The position message: JSON, {"v": 1, "site", "device", "sequence", "time_s", "position",
/// "covariance" (row-major), "fused", "tracked", "aps", "missing_aps", "maps"}.
std::string encode_position(const position_fix& fix);
/// csipos/v1/<site>/positions/<device>.
std::string position_topic(std::string_view site, std::string_view device);

}  // namespace csipos::live
