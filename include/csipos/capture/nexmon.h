// SPDX-License-Identifier: MIT
// Nexmon CSI UDP payloads (port 5500), one per received frame and (RX core, spatial stream):
// the header and the CSI of the chip's FFT, decoded exactly (docs/capture.md).
//
// Header, after the Ethernet/IPv4/UDP headers:
//   new firmware: magic 0x1111 (2 bytes), int8 RSSI, uint8 frame control, then
//   old firmware: magic 0x11111111 (4 bytes), then
//   both:         source MAC (6), sequence control (uint16), core/stream (uint16),
//                 chanspec (uint16), chip id (uint16), NFFT CSI words (uint32 each).
// CSI words per chip:
//   4339, 43455c0: int16 I then int16 Q (Q first on pre-2020 43455c0 firmware: q_before_i);
//   4358:   bit 22 sign I, bits 21..14 |I|, bit 13 sign Q, bits 12..5 |Q|, bits 4..0 exponent;
//   4366c0: bit 29 sign I, bits 28..18 |I|, bit 17 sign Q, bits 16..6 |Q|, bits 5..0 exponent;
//   value = +-|m| * 2^e with e two's complement - exact, no per-packet autoscale (autoscale
//   would destroy the relative amplitude of antennas, which arrive in separate packets).
// Core/stream field: core = bits 0..2, stream = bits 3..5 (4339, 43455c0, 4358);
//   core = bits 8..10, stream = bits 11..13 (4366c0).
// Chanspec: channel = bits 0..7, bandwidth code = bits 11..13 (2, 3, 4, 5 = 20, 40, 80, 160 MHz).
#pragma once

#include "csipos/core/complex.h"

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace csipos::capture {

enum class nexmon_chip { bcm4339, bcm43455c0, bcm4358, bcm4366c0 };

/// "4339", "43455c0", "4358", "4366c0".
std::string to_string(nexmon_chip chip);
nexmon_chip nexmon_chip_from_string(const std::string& name);
inline void parse(const std::string& name, nexmon_chip& out) { out = nexmon_chip_from_string(name); }

/// The chip a frame header's chip id names: 0x0065 43455c0, 0x006a 4366c0 (nexmon_csi since
/// 2020); nullopt for the ids that name none (0xdead of older builds, 0 of csipos's own exports
/// before it wrote one, anything else).
std::optional<nexmon_chip> chip_named_by(std::uint16_t chip_id);
/// The id a frame of `chip` carries: the inverse of chip_named_by, 0xdead for 4339 and 4358.
std::uint16_t chip_id_of(nexmon_chip chip);

struct nexmon_header {
  /// 1: old firmware (4-byte magic, no RSSI), 2: new firmware (2-byte magic, RSSI, frame control).
  int generation = 2;
  /// RSSI [dBm] and frame control byte (generation 2 only).
  std::optional<int> rssi_dbm;
  std::uint8_t frame_control = 0;
  std::array<std::uint8_t, 6> source_mac{};
  /// Sequence number (sequence control >> 4) and fragment number (its low 4 bits).
  std::uint16_t sequence = 0, fragment = 0;
  int core = 0, stream = 0;
  std::uint16_t chanspec = 0, chip_id = 0;
  int channel = 0;
  /// From the chanspec; 0 when the code is not 20/40/80/160 MHz.
  double bandwidth_hz = 0.0;
};

struct nexmon_frame {
  nexmon_header header;
  /// CSI [NFFT] in the chip's raw FFT order (index k is subcarrier k for k < NFFT/2, k - NFFT
  /// otherwise).
  std::vector<cf32> csi;
};

struct nexmon_options {
  nexmon_chip chip = nexmon_chip::bcm4366c0;
  /// 43455c0 firmware before mid-2020 wrote Q before I.
  bool q_before_i = false;
};

/// A payload that is not a Nexmon frame says why (a short static reason), so importers count
/// skips by reason.
struct nexmon_decode_result {
  std::optional<nexmon_frame> frame;
  std::string_view skip_reason;
};

/// Decodes one UDP payload. Never throws on bad bytes; never allocates more than the payload
/// implies.
nexmon_decode_result decode_nexmon_payload(std::span<const std::uint8_t> payload, const nexmon_options& options);

/// The header alone and where the CSI words are (for importers that decode straight into
/// their own buffers): csi_words is the NFFT words' bytes.
struct nexmon_header_result {
  std::optional<nexmon_header> header;
  std::string_view skip_reason;
  std::span<const std::uint8_t> csi_words;
};
nexmon_header_result decode_nexmon_header(std::span<const std::uint8_t> payload, const nexmon_options& options);

/// Decodes csi_words.size() / 4 CSI words into out (same count), no allocation.
void decode_nexmon_words(std::span<const std::uint8_t> csi_words, const nexmon_options& options, std::span<cf32> out);

/// The packed floating-point CSI words, exactly (exposed for tests).
cf32 decode_nexmon_float_4366c0(std::uint32_t word);
cf32 decode_nexmon_float_4358(std::uint32_t word);

/// "aa:bb:cc:dd:ee:ff"; parse throws csipos::error for anything else.
std::string mac_to_string(const std::array<std::uint8_t, 6>& mac);
std::array<std::uint8_t, 6> mac_from_string(const std::string& text);

}  // namespace csipos::capture
