// SPDX-License-Identifier: MIT
// From one packet's reports to one position: the fusion service's step between the
// aligner and the tracker, and the message it publishes on csipos/v1/<site>/positions/<device>.
//
// The rules that need only each map's moments run here - averaging, Gaussian conflation
// (per-axis) and its full-covariance form - which is what the paper's central processor
// receives: D + D (D + 1) / 2 reals per (AP, TX) map instead of the map (fusion/transfer.h);
// and the rules on the maps themselves when the reports carry them: probability conflation, and
// NN fusion with a layer trained offline (`csipos fuse --method nn --save-weights`).
// The position equals `csipos fuse` on the same maps to rounding (tests/integration).
#pragma once

#include "csipos/fusion/fuse.h"
#include "csipos/live/report_aligner.h"

#include <array>
#include <string>
#include <vector>

namespace csipos::live {

/// What a fix's covariance is (docs/fusion.md, "Calibrated covariances").
enum class fix_covariance {
  /// The rule's fusion of the reports' covariances, as they came.
  fused,
  /// That, scaled by the rule's calibration (fusion-service --calibration): its ellipses, with
  /// ellipse_scales, are the calibrated ones.
  calibrated,
  /// The tracker's posterior.
  tracked,
};
/// "fused", "calibrated", "tracked".
std::string to_string(fix_covariance kind);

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
  /// The rule that made the fix: the service's, or averaging when NN fusion lacked one of its
  /// maps (the layer weighs all B' of them; averaging is what it was trained from).
  fusion::method rule = fusion::method::averaging;
  /// NN fusion: maps of (AP, TX) the layer has no slot for, left out.
  int num_unused_maps = 0;
  /// Averaging of networks on different grids: another --grid of the room, or another room's
  /// network (whose means are in that room's frame). Counted and said by the service.
  bool mixed_grids = false;
  /// What `covariance` is; and whether every report stated its networks' calibrated covariances
  /// (report flags bit 1).
  fix_covariance covariance_kind = fix_covariance::fused;
  bool inputs_calibrated = false;
  /// The nominal 50 / 90 / 95 % ellipses are {x : (x - position)' covariance^-1 (x - position)
  /// <= ellipse_scales[k] q_k}, q_k the chi-square quantile of the dimension: the calibrated
  /// ellipses for a calibrated fix, the Gaussian ones (ones) otherwise.
  std::array<double, 3> ellipse_scales{1.0, 1.0, 1.0};
};

/// NN fusion's trained layer as the service runs it: x_hat = G_bar [p[1]; ...; p[B']] over the
/// maps of `slots` (slot b: the receiver whose map is p[b], as the NN-weights file names it and
/// the reports carry it). residual_covariance [D, D] is the layer's error covariance on its held-out
/// rows: the fix's covariance, which the linear layer itself does not give and the tracker needs.
struct nn_layer {
  fusion::linear_fusion layer;
  std::vector<receiver_id> slots;
  std::vector<double> residual_covariance;
  /// Its grid's id (grid/grid_fingerprint.h): the reports' grid_id must equal it.
  std::uint64_t grid_id = 0;
  /// The fusion context that runs this layer (it points into *this).
  fusion::fuse_context context() const {
    fusion::fuse_context c;
    c.nn = &layer;
    c.nn_covariance = residual_covariance;
    return c;
  }
};

/// Fuses every (AP, TX) estimate of `set` with `m` (fusion::fuse): from the moments the
/// reports carry (each a mean and a full covariance), and from their maps where the rule reads
/// maps (fusion::reads(m).maps; every estimate's map must have the context grid's K points, or
/// the layer's). NN fusion stacks the maps in `nn_slots` order (the context's layer); a packet
/// missing one of them is averaged instead (fix.rule says so), maps without a slot are left out
/// (counted). The context's D is the reports'. Throws when the rule's inputs are missing, when
/// the reports disagree on dims, or a map is missing or of another size.
position_fix fuse_set(const aligned_set& set, fusion::method m, const fusion::fuse_context& context = {},
                      std::span<const receiver_id> nn_slots = {});

/// The position message: JSON, {"v": 1, "site", "device", "sequence", "time_s", "position",
/// "covariance" (row-major), "fused", "tracked", "aps", "missing_aps", "maps", "rule",
/// "covariance_kind", "inputs_calibrated", "ellipse_levels", "ellipse_scales"} - rule as `csipos
/// fuse --method` names it.
std::string encode_position(const position_fix& fix);
/// csipos/v1/<site>/positions/<device>.
std::string position_topic(std::string_view site, std::string_view device);

}  // namespace csipos::live
