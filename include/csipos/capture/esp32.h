// SPDX-License-Identifier: MIT
// ESP32-CSI-Tool CSV logs: lines "CSI_DATA,<role>,<mac>,<rssi>,...,<len>,[v0 v1 ...]" with the
// tool's columns (type, role, mac, rssi, rate, sig_mode, mcs, bandwidth, smoothing,
// not_sounding, aggregation, stbc, fec_coding, sgi, noise_floor, ampdu_cnt, channel,
// secondary_channel, local_timestamp, ant, sig_len, rx_state, real_time_set, real_timestamp,
// len, CSI_DATA); a header line naming them is used when present. The CSI buffer follows
// Espressif's documented layout: int8 pairs, imaginary part first, then real; on a 20 MHz
// channel (secondary channel none) the L-LTF's 64 subcarriers in the order 0..31, -32..-1,
// followed for HT frames (sig_mode 1) by the HT-LTF's 64 in the same order.
#pragma once

#include "csipos/capture/csi_capture.h"

#include <filesystem>
#include <span>
#include <string>

namespace csipos::capture {

enum class esp32_ltf {
  /// Legacy long training field: tones +-1..26 trained (every frame has it).
  lltf,
  /// HT long training field: tones +-1..28 trained (HT frames only; others are dropped).
  htltf,
};

esp32_ltf esp32_ltf_from_string(const std::string& name);

struct esp32_import_options {
  esp32_ltf ltf = esp32_ltf::lltf;
  /// Keep only this transmitter MAC ("aa:bb:cc:dd:ee:ff", case-insensitive); empty: all.
  std::string source_mac;
};

/// A CSV log -> csi_capture (MR = MT = 1, W = 64, time = the unwrapped local_timestamp [s]).
/// Lines that are not CSI_DATA, malformed, or of an unsupported layout (HT40) are counted.
csi_capture import_esp32(const std::filesystem::path& path, const esp32_import_options& options);
csi_capture import_esp32_text(std::string_view text, const esp32_import_options& options);

}  // namespace csipos::capture
