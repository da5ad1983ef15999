// SPDX-License-Identifier: MIT
// The inverse of io/nexmon.h: CSI into the chip's words, frames into Nexmon UDP payloads, and
// payloads into Ethernet/IPv4/UDP pcap records - what the firmware would have sent. Used to
// replay simulated campaigns through the live path (`csipos agent`) and to write test fixtures.
//
// Exactness: every value a chip can produce encodes to a word that decodes to it bit for bit
// (decode(encode(decode(w))) == decode(w)); any other value goes to the nearest representable
// one (round to nearest on the shared exponent's grid), so |error| <= 2^(e-1) per component
// with e the word's exponent, i.e. a relative error of at most 2^-11 (4366c0) or 2^-8 (4358)
// of the larger component while it is above the smallest exponent's range (2^-22 / 2^-9);
// below it, half the smallest step. Values beyond the format's range saturate; the int16 chips
// round to nearest and saturate (NaN to 0).
#pragma once

#include "csipos/core/complex.h"
#include "csipos/capture/nexmon.h"

#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

namespace csipos::capture {

std::uint32_t encode_nexmon_float_4366c0(cf32 value);
std::uint32_t encode_nexmon_float_4358(cf32 value);

/// The chanspec of a channel and bandwidth (20, 40, 80 or 160 MHz; throws otherwise): channel
/// and bandwidth bits only (no band or sideband bits). The channel is the centre channel, as the
/// importer reads it (42 for 80 MHz at 36-48).
std::uint16_t nexmon_chanspec(int channel, double bandwidth_hz);

/// One new-firmware (generation 2) payload: magic 0x1111, RSSI (0 when absent), frame control,
/// MAC, sequence control (sequence << 4 | fragment), core/stream in the chip's bits, the header's
/// chanspec and chip id, then `csi_raw_order` (NFFT values, the chip's FFT order) as words.
/// Throws csipos::error when NFFT does not match the chanspec's bandwidth, core/stream > 7,
/// sequence > 4095, fragment > 15, RSSI outside int8, or the header is not generation 2.
std::vector<std::uint8_t> encode_nexmon_payload(const nexmon_header& header, std::span<const cf32> csi_raw_order,
                                                const nexmon_options& options);

/// The num_rx x num_tx payloads of one dataset row `csi_wrt` [W, MR, MT] (centred subcarrier
/// order, io/dataset.h): one per (RX core r, spatial stream t), core-major as the firmware
/// sends them, each with `header`'s MAC, sequence and chanspec (its core and stream are set
/// here). The inverse of nexmon_grouper: the grouper turns them back into the row, quantised to
/// the chip's format.
std::vector<std::vector<std::uint8_t>> encode_nexmon_row(std::span<const cf32> csi_wrt, int num_rx, int num_tx,
                                                         nexmon_header header, const nexmon_options& options);

/// An Ethernet II / IPv4 / UDP frame (to port 5500 from 5500, 10.10.10.10 -> 255.255.255.255,
/// as nexmon_csi sends) around a payload.
std::vector<std::uint8_t> nexmon_udp_frame(std::span<const std::uint8_t> payload);

/// Accumulates pcap records (Ethernet link type, microsecond stamps) and writes them atomically.
class pcap_writer {
 public:
  pcap_writer();
  /// Appends one record of `frame` captured at `time_s` (seconds since the epoch, >= 0).
  void add(double time_s, std::span<const std::uint8_t> frame);
  const std::vector<std::uint8_t>& bytes() const { return bytes_; }
  /// Writes `<path>.partial`, then renames it into place (io/text_file.h).
  void write(const std::filesystem::path& path) const;

 private:
  std::vector<std::uint8_t> bytes_;
};

}  // namespace csipos::capture
