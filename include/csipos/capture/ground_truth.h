// SPDX-License-Identifier: MIT
// Ground truth from a motion-capture system and its alignment to CSI time stamps (the paper's
// set-up: NTP-synchronised clocks, then matching of measurement times, section V-A).
#pragma once

#include "csipos/capture/csi_capture.h"

#include <filesystem>
#include <string>
#include <vector>

namespace csipos::capture {

/// Which columns of the CSV hold what, and their units.
struct ground_truth_format {
  std::string time_column = "time", x_column = "x", y_column = "y";
  /// Empty: 2-D positions.
  std::string z_column;
  /// Seconds per unit of the time column (1e-3 for milliseconds), > 0.
  double time_unit_s = 1.0;
  /// Metres per unit of the position columns (1e-3 for millimetres), > 0.
  double position_unit_m = 1.0;
};

struct ground_truth {
  int num_dims = 2;
  /// Strictly increasing sample times [s] and positions [n, D] [m].
  std::vector<double> time_s, positions;
};

/// Reads the CSV (header line required); rows are sorted by time, and repeated time stamps are
/// an error naming the line. Throws csipos::error naming file, line and column.
ground_truth read_ground_truth(const std::filesystem::path& path, const ground_truth_format& format);

struct alignment_config {
  /// Added to every CSI time stamp to put it on the ground-truth clock [s].
  double clock_offset_s = 0.0;
  /// Largest interval between the two ground-truth samples around a CSI time stamp that is
  /// still interpolated [s], > 0; wider gaps (tracking lost) drop the CSI row.
  double max_gap_s = 0.1;
};

struct alignment {
  /// Capture rows kept, in order, and their interpolated positions [kept, D].
  std::vector<std::size_t> rows;
  std::vector<double> positions;
  std::size_t outside_coverage = 0, in_gaps = 0;
};

/// Linear interpolation of the ground truth at t_csi + clock_offset_s for every CSI time.
alignment align_to_ground_truth(const std::vector<double>& csi_time_s, const ground_truth& truth,
                                const alignment_config& config);

/// The rows `keep` of a capture, in that order (the caller counts what it dropped).
csi_capture select_rows(const csi_capture& capture, const std::vector<std::size_t>& keep);

}  // namespace csipos::capture
