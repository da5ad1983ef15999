// SPDX-License-Identifier: MIT
// Linux 802.11n CSI Tool (Intel 5300) log files, as written by log_to_file: records of a
// big-endian uint16 length, a code byte, and for code 0xBB (187) a beamforming-feedback record
// (read_bfee.c): timestamp_low, bfee_count, Nrx, Ntx, RSSI A/B/C, noise, AGC, antenna
// selection, payload length, rate flags, then 30 subcarrier groups of Nrx x Ntx int8 (I, Q)
// pairs packed at a 3-bit offset per group. The antenna permutation is applied as
// read_bf_file.m does; scaled CSI follows get_scaled_csi.m (docs/capture.md).
#pragma once

#include "csipos/core/complex.h"
#include "csipos/capture/csi_capture.h"

#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

namespace csipos::capture {

struct intel5300_record {
  std::uint32_t timestamp_low = 0;  // NIC clock [us], wraps at 2^32
  std::uint16_t bfee_count = 0;
  int num_rx = 0, num_tx = 0;
  std::uint8_t rssi_a = 0, rssi_b = 0, rssi_c = 0;
  std::int8_t noise = 0;
  std::uint8_t agc = 0, antenna_sel = 0;
  /// RX antenna that raw RX index j is (0-based; the reference's perm minus 1).
  std::array<int, 3> perm{0, 1, 2};
  std::uint16_t rate = 0;
  /// CSI [Ntx, Nrx, 30] after the permutation (the reference's `csi`).
  std::vector<cf32> csi;

  /// 40 MHz (rate flag bit 11).
  bool ht40() const { return (rate & 0x800) != 0; }
};

/// get_scaled_csi: CSI [Ntx, Nrx, 30] in linear units relative to the noise floor (RSSI,
/// AGC and noise from the record; noise -127 means -92 dBm; 2 and 3 TX streams rescaled by
/// sqrt(2) and sqrt(10^0.45)).
std::vector<std::complex<double>> intel5300_scaled_csi(const intel5300_record& record);

/// The grid of the 30 groups: W = 64 (128 at 40 MHz), the grouped tones trained.
ofdm_numerology intel5300_numerology(bool ht40, double carrier_hz);

/// Bytes of the packed CSI of Nrx x Ntx antenna pairs: 30 groups of 3 padding bits and 16 bits
/// per pair.
std::size_t intel5300_csi_bytes(int num_rx, int num_tx);
/// The packed CSI (`payload`, at least intel5300_csi_bytes long) as [Ntx, Nrx, 30], RX permuted
/// by the antenna selection byte when it is a permutation of 0..Nrx-1 (read_bf_file.m). Also the
/// CSI of PicoScenes' Intel 5300 frames. Throws csipos::error for counts outside 1..3 or short
/// data.
std::vector<cf32> unpack_intel5300_csi(std::span<const std::uint8_t> payload, int num_rx, int num_tx, std::uint8_t antenna_sel);

struct intel5300_parse {
  std::vector<intel5300_record> records;
  import_report report;
};

/// Parses a log held in memory. Bad records are counted, never fatal; a file cut mid-record
/// keeps the complete records before the cut.
intel5300_parse parse_intel5300(std::span<const std::uint8_t> bytes);

struct intel5300_import_options {
  /// Wi-Fi channel of the capture (the log does not record it); sets the carrier.
  int channel = 36;
  /// Keep the raw int8 CSI instead of get_scaled_csi's.
  bool raw = false;
  /// A log may mix antenna counts and bandwidths (the tool logs what each frame had): the rows of
  /// one shape are kept (the most frequent, or the selected), the others counted by shape.
  shape_selection shape;
};

/// Subcarrier numbers of the 30 groups: 20 MHz (Ng = 2) or 40 MHz (Ng = 4).
std::array<int, 30> intel5300_subcarriers(bool ht40);

/// A log file -> csi_capture: W = 64 (128 at 40 MHz), the 30 grouped tones trained, MR = Nrx,
/// MT = Ntx, time = the unwrapped NIC clock [s]. Records whose antennas or bandwidth differ
/// from the first are dropped and counted. Throws csipos::error naming an unreadable file.
csi_capture import_intel5300(const std::filesystem::path& path, const intel5300_import_options& options);
csi_capture import_intel5300_bytes(std::span<const std::uint8_t> bytes, const intel5300_import_options& options);

}  // namespace csipos::capture
