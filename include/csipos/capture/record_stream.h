// SPDX-License-Identifier: MIT
// Live input from the AX200/AX210 tools, one record at a time: FeitCSI records (a 272-byte
// header and the CSI) and PicoScenes frames (a u32 length and the frame), as the tools write
// them - appended to a growing file, or one per UDP datagram (FeitCSI's --udp mode). Records are
// cut from a byte stream (record_length), timed on their own clock for a replay (record_clock),
// and decoded onto the grid of the networks that will read them (record_decoder), as the
// importers decode them.
#pragma once

#include "csipos/core/ofdm_numerology.h"
#include "csipos/capture/csi_capture.h"
#include "csipos/capture/frame_assembly.h"
#include "csipos/capture/nexmon_grouper.h"
#include "csipos/capture/wrapping_clock.h"

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <tuple>

namespace csipos::capture {

enum class record_format { feitcsi, picoscenes };
const char* to_string(record_format format);
/// "feitcsi" or "picoscenes"; throws csipos::error naming the valid ones.
record_format record_format_from_string(const std::string& name);

/// Bytes of the complete record at the start of `bytes`; 0 while it is incomplete. Throws
/// csipos::error for bytes that cannot start a record (a damaged header: where the next record
/// starts is then unknown).
std::size_t record_length(record_format format, std::span<const std::uint8_t> bytes);

/// A record's own clock [s], unwrapped over the records given in order: FeitCSI's FTM clock
/// (320 MHz, wraps at 13.4 s); PicoScenes' MVM clock (us, wraps at 71.6 min) or RxSBasic's time
/// stamp. As the importers time rows; nullopt for a record it cannot read.
class record_clock {
 public:
  explicit record_clock(record_format format) : format_(format) {}
  std::optional<double> next(std::span<const std::uint8_t> record);

 private:
  record_format format_;
  wrapping_clock clock_;
};

/// Records -> rows on one grid and antenna count (the networks'): a record of another shape or
/// carrier, a damaged one, or one csipos cannot read is counted under its reason, never fatal.
class record_decoder {
 public:
  /// `carrier_known`: frames on another carrier than grid.carrier_hz are dropped (PicoScenes
  /// records the carrier; FeitCSI does not, so its frames take the grid's).
  record_decoder(record_format format, const ofdm_numerology& grid, int num_rx, int num_tx, bool carrier_known = true);
  /// The row of one complete record, at `time_s`; its transmitter as source_mac (all zeros when
  /// the frame names none). Its sequence: PicoScenes' 802.11 sequence number where the frame has
  /// one; else (FeitCSI records carry none) the records' count modulo 2^16, which agrees between
  /// APs only when they hear the same frames - align by time then (docs/deploy.md).
  std::optional<nexmon_row> decode(std::span<const std::uint8_t> record, double time_s);
  /// packets_read: records given; rows_kept: rows made; dropped by reason.
  const import_report& report() const { return report_; }

 private:
  using grid_key = std::tuple<int, int, int, int, int, double>;  // format, width, tones, RX, TX, carrier
  /// The record's grid, made once per key by `make` and checked against the networks' shape
  /// and carrier (no grid then, and the reason).
  const planned_grid& grid_of(const grid_key& key, const std::function<planned_grid()>& make);
  std::nullopt_t dropped(std::string_view reason);

  record_format format_;
  ofdm_numerology target_;
  bool carrier_known_;
  capture_shape target_shape_;
  std::map<grid_key, planned_grid> grids_;
  import_report report_;
  std::uint16_t sequence_ = 0;
};

}  // namespace csipos::capture
