// SPDX-License-Identifier: MIT
// What every importer produces: the CSI of one receiver (one AP) as rows on an OFDM grid, with
// the capture's time stamps and an account of everything read, kept and dropped. Positions come
// later (ground_truth.h); write_capture_dataset turns captures plus positions into a
// dataset file (docs/dataset-format.md).
#pragma once

#include "csipos/core/complex.h"
#include "csipos/core/ofdm_numerology.h"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace csipos::capture {

/// Counts of an import: what was read and why anything was not kept.
struct import_report {
  std::size_t packets_read = 0;
  std::size_t rows_kept = 0;
  /// Reason -> count, e.g. "incomplete (core, stream) group" -> 3.
  std::map<std::string, std::size_t, std::less<>> dropped;

  /// Counts `count` rows or packets dropped for `reason`; allocates only the first time a reason
  /// appears (it runs once per bad packet).
  void drop(std::string_view reason, std::size_t count = 1) {
    const auto it = dropped.find(reason);
    if (it != dropped.end()) {
      it->second += count;
    } else {
      dropped.emplace(reason, count);
    }
  }
  std::size_t num_dropped() const;
  /// One line: "read 584 packets, kept 146 rows; dropped: 2 incomplete (core, stream) group".
  std::string summary() const;
  void merge(const import_report& other);
};

struct csi_capture {
  /// The grid; untrained tones are stored as 0.
  ofdm_numerology numerology;
  int num_rx = 1, num_tx = 1;
  /// Per row: capture time [s] and CSI [W, MR, MT] in centred subcarrier order.
  std::vector<double> time_s;
  std::vector<cf32> csi;
  import_report report;

  std::size_t num_rows() const { return time_s.size(); }
  std::size_t row_size() const {
    return static_cast<std::size_t>(numerology.num_subcarriers) * static_cast<std::size_t>(num_rx * num_tx);
  }
};

/// Appends `b`'s rows to `a` (same grid and antennas, else csipos::error naming `b_name`).
void append_capture(csi_capture& a, const csi_capture& b, const std::string& b_name);

/// Writes one AP's rows with positions [N, D] (N = capture rows) and the capture times to a
/// dataset file, atomically. `ap_name` names the AP; `created_by` is recorded.
void write_capture_dataset(const std::filesystem::path& path, const csi_capture& capture,
                           const std::vector<double>& positions, int num_dims, const std::string& ap_name,
                           const std::string& created_by);

}  // namespace csipos::capture
