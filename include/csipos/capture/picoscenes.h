// SPDX-License-Identifier: MIT
// PicoScenes capture files (.csi; ps-tools.github.io, and its open RXS parsing core): a sequence
// of little-endian modular frames - u32 frame length (of the bytes after it), u32 magic
// 0x20150315, u16 frame version (1), u8 segment count - then that many segments, each a u32
// length, a u8 name length, the NUL-terminated name, a u16 version and the segment's payload;
// after the segments, the received 802.11 frame (MPDU), whose second address is the transmitter.
// Segments read:
//   RxSBasic v1-v4   device type (u16), hardware timestamp (u64, us on the NICs)
//   MVMExtra v1      the AX200/AX210 firmware's 272-byte CSI header (after a u16 length); its
//                    microsecond clock (offset 88, u32) times MVM frames, as CSIKit does
//   CSI v1-v4        device, packet format (i8: 0 non-HT, 1 HT, 2 VHT, 3 HE-SU), bandwidth
//                    [MHz] (u16), carrier [Hz] (u64), tone / TX / RX counts, antenna selection,
//                    subcarrier offset (v2+), and the CSI: Intel MVM int16 pairs [RX, TX, tone]
//                    (intel_mvm.h) or the Intel 5300's packed 30 groups (intel5300.h)
// ExtraInfo (the receiving NIC's settings: chain masks, PLL, AGC) and any other segment are
// skipped by their length; nothing in them enters a dataset.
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

/// A modular frame's magic number (the u32 after its length).
inline constexpr std::uint32_t picoscenes_frame_magic = 0x20150315;

/// PicoScenes' device type codes (u16 in RxSBasic and CSI).
enum class picoscenes_device : std::uint16_t { qca9300 = 0x9300, iwl5300 = 0x5300, ax200 = 0x2000, ax210 = 0x2100, usrp = 0x1234 };
std::string to_string(picoscenes_device device);

struct picoscenes_frame {
  picoscenes_device device{};
  /// RxSBasic's hardware timestamp (us; 0 when the NIC set none, as AX200 frames mostly do).
  std::uint64_t timestamp = 0;
  /// MVMExtra's microsecond clock (wraps at 2^32), on AX200/AX210 frames.
  std::optional<std::uint32_t> mvm_clock_us;
  /// The MPDU's transmitter address (absent for frames without one: ACK, CTS).
  std::optional<std::array<std::uint8_t, 6>> transmitter;
  /// The MPDU's 802.11 sequence number (data and management frames; every AP hearing the frame
  /// sees the same one).
  std::optional<std::uint16_t> sequence;
  /// The CSI segment's description.
  int csi_version = 0;
  int packet_format = 0;  // 0 non-HT, 1 HT, 2 VHT, 3 HE-SU, 4 HE-MU, ...
  int bandwidth_mhz = 0;
  std::uint64_t carrier_hz = 0;
  int num_tones = 0, num_tx = 0, num_rx = 0;
  std::uint8_t antenna_sel = 0;
  int subcarrier_offset = 0;
  int firmware_version = 0;  // v4 only
  /// CSI [RX, TX, reported tone]: the MVM pairs as stored; the 5300's 30 groups after its RX
  /// permutation (raw int8 values: PicoScenes keeps no AGC or noise to scale them by).
  std::vector<cf32> csi;
};

struct picoscenes_parse {
  std::vector<picoscenes_frame> frames;
  import_report report;
};

/// Parses a file held in memory. A frame whose CSI cannot be read (another device, a version
/// or count csipos does not know, sizes that disagree) is counted by reason and skipped; a frame
/// length that leaves the file, or a wrong magic, ends the parse (where the next frame starts is
/// then unknown) and is counted. Without `with_csi` the frames' CSI stays empty (its sizes are
/// still checked): what a reader of their clocks or fields alone needs.
picoscenes_parse parse_picoscenes(std::span<const std::uint8_t> bytes, bool with_csi = true);

/// The format of a CSI segment's packet_format, for the tone plan; nullopt for HE-MU and later.
std::optional<mvm_format> picoscenes_format(int packet_format);

/// The grid a frame's CSI is reported on (MVM: its format's tone plan; 5300: the 30 groups), or
/// why there is none ("packet format 4 ...", "Intel 5300 at 80 MHz ...").
planned_grid picoscenes_grid(const picoscenes_frame& frame);

struct picoscenes_import_options {
  /// Keep only this transmitter (the MPDU's second address).
  std::optional<std::array<std::uint8_t, 6>> source_mac;
  /// Frames of several formats, widths or antenna counts in one file: one shape is kept.
  shape_selection shape;
};

/// Rows on the frame format's grid (MVM: pilots untrained, as for FeitCSI; 5300: the 30 grouped
/// tones), the carrier from the CSI segment; time [s] from the MVM clock (unwrapped, from its
/// first reading) on AX200/AX210 frames and the RxSBasic timestamp on others. The shape kept is
/// chosen among the frames --mac keeps.
csi_capture import_picoscenes(const std::filesystem::path& path, const picoscenes_import_options& options);
csi_capture import_picoscenes_bytes(std::span<const std::uint8_t> bytes, const picoscenes_import_options& options);

}  // namespace csipos::capture
