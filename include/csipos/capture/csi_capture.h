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
#include <optional>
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

/// What a dataset holds one of: the OFDM grid (W and its trained tones) and the antennas. Real
/// captures mix several - a 5300 log with 1, 2 and 3 TX antennas, an AX200 file with 52- and
/// 56-tone frames - so an import keeps one (select_shape) and counts the rest.
struct capture_shape {
  int num_subcarriers = 0;
  std::vector<int> used_subcarriers;
  int num_rx = 0, num_tx = 0;
  /// HE20 and VHT80 both have W = 256; their tones are 78.125 and 312.5 kHz apart.
  double subcarrier_spacing_hz = 312.5e3;
  friend bool operator==(const capture_shape&, const capture_shape&) = default;
  friend auto operator<=>(const capture_shape&, const capture_shape&) = default;
};
capture_shape shape_of(const csi_capture& capture);
/// "3 x 2 antennas, W = 64 (30 trained tones)", with ", 78.125 kHz apart" inside the brackets
/// for a spacing other than 312.5 kHz.
std::string label(const capture_shape& shape);

/// Which shape an import keeps when its frames (or a survey's files) have several: the one with
/// the most rows among those matching every field given (`csipos import --select-antennas 3x2
/// --select-tones 30`); of equally many, the one with more values per row, then the first seen.
struct shape_selection {
  std::optional<int> num_rx, num_tx, num_tones;
  bool matches(const capture_shape& shape) const;
  /// "3 x 2 antennas, 30 trained tones", or "any shape".
  std::string text() const;
};
/// The kept shape among `shapes` (each with its row count, in the order first seen); nullopt
/// when none matches `selection` (then nothing is kept, and every row counts under its shape).
std::optional<capture_shape> select_shape(const std::vector<std::pair<capture_shape, std::size_t>>& shapes,
                                          const shape_selection& selection);
/// The drop reason of rows of another shape than the kept one: "another shape: 3 x 1 antennas, ...".
inline constexpr std::string_view other_shape_prefix = "another shape: ";
std::string other_shape_reason(const capture_shape& shape);

/// Appends `b`'s rows to `a` (same grid and antennas, else csipos::error naming `b_name`).
void append_capture(csi_capture& a, const csi_capture& b, const std::string& b_name);

/// Writes one AP's rows with positions [N, D] (N = capture rows) and the capture times to a
/// dataset file, atomically. `ap_name` names the AP; `created_by` is recorded.
void write_capture_dataset(const std::filesystem::path& path, const csi_capture& capture,
                           const std::vector<double>& positions, int num_dims, const std::string& ap_name,
                           const std::string& created_by);

}  // namespace csipos::capture
