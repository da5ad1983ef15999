// SPDX-License-Identifier: MIT
// A Nexmon CSI capture (pcap) -> csi_capture: per-(core, stream) packets grouped by (source MAC,
// sequence number) into MR x MT matrices, centred subcarrier order, the chanspec's grid, the
// pcap time stamps (docs/capture.md).
#pragma once

#include "csipos/capture/csi_capture.h"
#include "csipos/capture/nexmon.h"

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>

namespace csipos::capture {

struct nexmon_import_options {
  nexmon_options decode;
  /// UDP destination port of the CSI packets.
  std::uint16_t udp_port = 5500;
  /// Keep only frames from this transmitter / on this channel / of this bandwidth [Hz].
  std::optional<std::array<std::uint8_t, 6>> source_mac;
  std::optional<int> channel;
  std::optional<double> bandwidth_hz;
  /// RX cores MR and spatial streams MT of a complete group; 0: the largest index seen + 1.
  int num_rx = 0, num_tx = 0;
  /// Since mid-2020 the firmware overwrites CSI words 0..2 (40/80 MHz) or 28..30 (20 MHz) with
  /// PHY status; the trained tones among them are marked untrained (stored as 0).
  bool phy_status_words = true;
};

/// Imports a pcap file; throws csipos::error naming the file for an unreadable capture or one
/// that mixes bandwidths after filtering. Bad packets are counted in the report, not fatal.
csi_capture import_nexmon(const std::filesystem::path& pcap, const nexmon_import_options& options);
/// The same from a capture in memory (fuzzing).
csi_capture import_nexmon_bytes(std::span<const std::uint8_t> pcap, const nexmon_import_options& options);

/// Centre frequency [Hz] of a Wi-Fi channel number (5 GHz band for 32..177, 2.4 GHz for 1..14).
double wifi_channel_frequency_hz(int channel);

}  // namespace csipos::capture
