// SPDX-License-Identifier: MIT
// FeitCSI capture files (Intel AX200/AX210, Wi-Fi 6/6E; feitcsi.kuskosoft.com/csi_format):
// records of a 272-byte little-endian header - CSI size in bytes (0), FTM clock (8, 320 MHz
// ticks, wraps at 2^32), host time [us] (12, 0 when not set), RX and TX counts (46, 47), number
// of subcarriers (52), RSSI per chain (60, 64), source MAC (68), rate flags (92: MCS bits 0-3,
// format bits 8-10 - legacy OFDM, HT, VHT, HE, EHT - width bits 11-13, 20 to 320 MHz) - then the
// CSI in the firmware's layout (intel_mvm.h): int16 pairs [RX, TX, reported tone], the pilots
// zero (docs/capture.md).
#pragma once

#include "csipos/core/complex.h"
#include "csipos/capture/csi_capture.h"
#include "csipos/capture/frame_assembly.h"
#include "csipos/capture/intel_mvm.h"

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <vector>

namespace csipos::capture {

/// Bytes of a record's header; its first u32 is the size of the CSI after it.
inline constexpr std::size_t feitcsi_header_bytes = 272;

struct feitcsi_record {
  std::uint32_t ftm_clock = 0;     // 320 MHz ticks
  std::uint64_t host_time_us = 0;  // 0: not recorded
  int num_rx = 0, num_tx = 0, num_subcarriers = 0;
  std::uint32_t rssi_1 = 0, rssi_2 = 0;
  std::array<std::uint8_t, 6> source_mac{};
  std::uint32_t rate_flags = 0;
  /// CSI [RX, TX, reported tone] as stored.
  std::vector<cf32> csi;

  mvm_format format() const { return static_cast<mvm_format>((rate_flags >> 8) & 7u); }
  /// 20, 40, 80, 160 or 320.
  int width_mhz() const { return 20 << ((rate_flags >> 11) & 7u); }
  int mcs() const { return static_cast<int>(rate_flags & 0xfu); }
};

struct feitcsi_parse {
  std::vector<feitcsi_record> records;
  import_report report;
};

/// Parses a file held in memory. A record whose sizes disagree is counted and ends the parse
/// (the next header's place is then unknown); a file cut mid-record keeps the records before.
feitcsi_parse parse_feitcsi(std::span<const std::uint8_t> bytes);

/// The grid of a tone plan's frames: pilots and padding entries untrained (PicoScenes' AX200
/// frames use it too).
frame_grid mvm_frame_grid(const mvm_tone_plan& plan, int num_rx, int num_tx);

/// The grid of a record's tones (its format's tone plan, at `carrier_hz`: the file records none),
/// or why it has none.
planned_grid feitcsi_grid(const feitcsi_record& record, double carrier_hz);

struct feitcsi_import_options {
  /// The capture's carrier [Hz] (the file does not record it); metadata only.
  double carrier_hz = 5.18e9;
  /// Keep only this transmitter.
  std::optional<std::array<std::uint8_t, 6>> source_mac;
  /// Frames of several formats, widths or antenna counts in one file: one shape is kept.
  shape_selection shape;
};

/// Rows on the format's grid, the pilots left untrained (0); time from the FTM clock [s], unwrapped
/// over every frame of the file and starting at its first reading (not at 0). The shape kept is
/// chosen among the frames --mac keeps.
csi_capture import_feitcsi(const std::filesystem::path& path, const feitcsi_import_options& options);
csi_capture import_feitcsi_bytes(std::span<const std::uint8_t> bytes, const feitcsi_import_options& options);

}  // namespace csipos::capture
