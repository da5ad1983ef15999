// SPDX-License-Identifier: MIT
// Nexmon frames into rows as they arrive (the live agent's input): one row per packet
// of a transmitter, holding every (RX core, spatial stream) pair, grouped as `import_nexmon`
// groups a capture - a new sequence number, or a pair the open packet already has, starts a
// new one - but handed on as soon as it is complete instead of at the end of a file.
#pragma once

#include "csipos/core/complex.h"
#include "csipos/core/ofdm_numerology.h"
#include "csipos/capture/csi_capture.h"
#include "csipos/capture/nexmon.h"

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace csipos::capture {

struct nexmon_row {
  std::array<std::uint8_t, 6> source_mac{};
  std::uint16_t sequence = 0;
  /// The capture time of its first frame [s].
  double time_s = 0.0;
  /// [W, MR, MT], centred subcarrier order, tones outside numerology.used_subcarriers zero: a
  /// dataset row (io/dataset.h).
  std::vector<cf32> csi;
};

class nexmon_grouper {
 public:
  /// Rows of num_rx x num_tx pairs on `numerology` (its W must be the frames' FFT size; its
  /// used_subcarriers are the tones kept). Frames of another bandwidth are dropped (counted).
  nexmon_grouper(const ofdm_numerology& numerology, int num_rx, int num_tx, const nexmon_options& decode);

  /// One UDP payload captured at time_s: the row it completes, if any. Never throws on bad bytes.
  std::optional<nexmon_row> add(std::span<const std::uint8_t> payload, double time_s);
  /// Drops (and counts) open packets whose first frame is older than max_age_s at now_s.
  void expire(double now_s, double max_age_s);

  /// Frames read, rows handed on, and what was dropped by reason.
  const import_report& report() const { return report_; }

 private:
  struct open_row {
    nexmon_row row;
    std::uint32_t seen = 0;  // bit per (core, stream)
  };
  ofdm_numerology numerology_;
  int num_rx_, num_tx_;
  nexmon_options decode_;
  std::uint32_t complete_;
  std::vector<std::uint8_t> trained_;  // [W]
  std::vector<cf32> words_;            // one frame decoded, raw FFT order
  std::map<std::array<std::uint8_t, 6>, open_row> open_;
  import_report report_;
  // Drop reasons, made once: they name the pairs expected, and an incomplete packet's count.
  std::string beyond_reason_;
  std::vector<std::string> incomplete_reasons_;  // [pairs seen]
  void drop_incomplete(std::uint32_t seen);
};

}  // namespace csipos::capture
