// SPDX-License-Identifier: MIT
#include "csipos/capture/picoscenes.h"

#include "csipos/core/error.h"
#include "csipos/io/text_file.h"
#include "csipos/capture/feitcsi.h"
#include "csipos/capture/frame_assembly.h"
#include "csipos/capture/intel5300.h"
#include "csipos/capture/wrapping_clock.h"
#include "little_endian_impl.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <map>
#include <string_view>
#include <tuple>

namespace csipos::capture {

std::string to_string(picoscenes_device d) {
  switch (d) {
    case picoscenes_device::qca9300: return "QCA9300";
    case picoscenes_device::iwl5300: return "Intel 5300";
    case picoscenes_device::ax200: return "Intel AX200";
    case picoscenes_device::ax210: return "Intel AX210";
    case picoscenes_device::usrp: return "USRP";
  }
  return fmt::format("device 0x{:04x}", static_cast<unsigned>(d));
}

std::optional<mvm_format> picoscenes_format(int packet_format) {
  switch (packet_format) {
    case 0: return mvm_format::legacy_ofdm;
    case 1: return mvm_format::ht;
    case 2: return mvm_format::vht;
    case 3: return mvm_format::he;
    default: return std::nullopt;
  }
}

namespace {

bool is_mvm(picoscenes_device d) { return d == picoscenes_device::ax200 || d == picoscenes_device::ax210; }

// The CSI segment's fields; its layout grew a field per version (RXS parsing core, CSISegment):
// v1 ... antenna selection, buffer length; v2 adds the subcarrier offset (u16) before the
// length; v3 the CSI count (u16) before the antenna selection; v4 the firmware version (u8)
// after the device type. Returns the drop reason, or empty.
std::string read_csi_segment(std::span<const std::uint8_t> p, int version, bool with_csi, picoscenes_frame& f) {
  if (version < 1 || version > 4) return fmt::format("CSI segment version {} (not read)", version);
  const std::size_t fw = version >= 4 ? 1 : 0;
  const std::size_t header = version == 1 ? 35 : version == 2 ? 37 : version == 3 ? 39 : 40;
  if (p.size() < header) return "damaged CSI segment (shorter than its header)";
  f.csi_version = version;
  f.device = static_cast<picoscenes_device>(read_le<std::uint16_t>(p, 0));
  if (fw) f.firmware_version = p[2];
  f.packet_format = static_cast<std::int8_t>(p[2 + fw]);
  f.bandwidth_mhz = read_le<std::uint16_t>(p, 3 + fw);
  f.carrier_hz = read_le<std::uint64_t>(p, 5 + fw);
  f.num_tones = read_le<std::uint16_t>(p, 25 + fw);
  f.num_tx = p[27 + fw];
  f.num_rx = p[28 + fw];
  int num_csi = 1;
  std::size_t at = 30 + fw;  // after numESS
  if (version >= 3) {
    num_csi = read_le<std::uint16_t>(p, at);
    at += 2;
  }
  f.antenna_sel = p[at++];
  if (version >= 2) {
    f.subcarrier_offset = read_le<std::int16_t>(p, at);
    at += 2;
  }
  const std::size_t length = read_le<std::uint32_t>(p, at);
  at += 4;
  if (p.size() - at < length) return "damaged CSI segment (its data leaves the segment)";
  const auto data = p.subspan(at, length);
  if (is_mvm(f.device)) {
    if (num_csi != 1) return fmt::format("{} CSI matrices in one frame (not read)", num_csi);
    if (f.num_rx < 1 || f.num_rx > 8 || f.num_tx < 1 || f.num_tx > 8 || f.num_tones < 1 ||
        length != 4u * static_cast<std::size_t>(f.num_tones * f.num_rx * f.num_tx)) {
      return "damaged Intel MVM CSI (sizes disagree)";
    }
    if (with_csi) {
      f.csi.resize(length / 4);
      decode_int16_pairs(data, f.csi);
    }
    return {};
  }
  if (f.device == picoscenes_device::iwl5300) {
    // The TX count is the data's (TX plus extension streams), as the RXS parsing core takes it.
    if (f.num_rx < 1 || f.num_rx > 3 || length < 12) return "damaged Intel 5300 CSI (sizes disagree)";
    const int num_tx = static_cast<int>((length - 12) / 60 / static_cast<std::size_t>(f.num_rx));
    if (num_tx < 1 || num_tx > 3 || length != intel5300_csi_bytes(f.num_rx, num_tx)) return "damaged Intel 5300 CSI (sizes disagree)";
    f.num_tx = num_tx;
    f.num_tones = 30;
    if (!with_csi) return {};
    const auto by_tx = unpack_intel5300_csi(data, f.num_rx, num_tx, f.antenna_sel);  // [Ntx, Nrx, 30]
    f.csi.resize(by_tx.size());
    const auto nrx = static_cast<std::size_t>(f.num_rx), ntx = static_cast<std::size_t>(num_tx);
    for (std::size_t tx = 0; tx < ntx; ++tx) {
      for (std::size_t rx = 0; rx < nrx; ++rx) {
        std::copy_n(by_tx.begin() + static_cast<std::ptrdiff_t>((tx * nrx + rx) * 30), 30,
                    f.csi.begin() + static_cast<std::ptrdiff_t>((rx * ntx + tx) * 30));
      }
    }
    return {};
  }
  return to_string(f.device) + " CSI (not read by csipos)";
}

// The transmitter of an 802.11 frame: its second address, which ACK and CTS frames lack.
std::optional<std::array<std::uint8_t, 6>> transmitter_of(std::span<const std::uint8_t> mpdu) {
  if (mpdu.size() < 16) return std::nullopt;
  const unsigned type = (mpdu[0] >> 2) & 3u, subtype = (mpdu[0] >> 4) & 0xfu;
  if (type == 3 || (type == 1 && (subtype == 12 || subtype == 13))) return std::nullopt;
  std::array<std::uint8_t, 6> mac;
  std::memcpy(mac.data(), mpdu.data() + 10, 6);
  return mac;
}

// The sequence number of a data or management frame: bits 4-15 of its sequence control field.
std::optional<std::uint16_t> sequence_of(std::span<const std::uint8_t> mpdu) {
  if (mpdu.size() < 24) return std::nullopt;
  const unsigned type = (mpdu[0] >> 2) & 3u;
  if (type != 0 && type != 2) return std::nullopt;
  return static_cast<std::uint16_t>(read_le<std::uint16_t>(mpdu, 22) >> 4);
}

}  // namespace

picoscenes_parse parse_picoscenes(std::span<const std::uint8_t> b, bool with_csi) {
  picoscenes_parse out;
  std::size_t at = 0;
  while (at < b.size()) {
    if (b.size() - at < 4) {
      out.report.drop("truncated frame at the end of the file");
      break;
    }
    const std::size_t length = read_le<std::uint32_t>(b, at);
    if (b.size() - at - 4 < length) {
      out.report.drop("truncated frame at the end of the file");
      break;
    }
    ++out.report.packets_read;
    const auto frame = b.subspan(at + 4, length);
    if (length < 7 || read_le<std::uint32_t>(frame, 0) != picoscenes_frame_magic) {
      out.report.drop("not a PicoScenes frame (wrong magic); the rest of the file is unread");
      break;
    }
    at += 4 + length;
    if (const auto version = read_le<std::uint16_t>(frame, 4); version != 1) {
      out.report.drop(fmt::format("frame version {} (not read)", version));
      continue;
    }
    picoscenes_frame f;
    std::string reason;
    bool have_basic = false, have_csi = false;
    std::size_t pos = 7;
    for (int s = 0; s < frame[6] && reason.empty(); ++s) {
      if (frame.size() - pos < 4 || frame.size() - pos - 4 < read_le<std::uint32_t>(frame, pos)) {
        reason = "damaged segment (its length leaves the frame)";
        break;
      }
      const auto segment = frame.subspan(pos + 4, read_le<std::uint32_t>(frame, pos));
      pos += 4 + segment.size();
      if (segment.empty() || segment.size() < 3u + segment[0]) {
        reason = "damaged segment (its name leaves the segment)";
        break;
      }
      std::string_view name(reinterpret_cast<const char*>(segment.data() + 1), segment[0]);
      while (!name.empty() && name.back() == '\0') name.remove_suffix(1);
      const int version = read_le<std::uint16_t>(segment, 1u + segment[0]);
      const auto payload = segment.subspan(3u + segment[0]);
      if (name == "RxSBasic") {
        if (version < 1 || version > 4) {
          reason = fmt::format("RxSBasic segment version {} (not read)", version);
        } else if (payload.size() < 10) {
          reason = "damaged RxSBasic segment";
        } else {
          f.timestamp = read_le<std::uint64_t>(payload, 2);
          have_basic = true;
        }
      } else if (name == "MVMExtra") {
        if (version == 1 && payload.size() >= 2 + 92) f.mvm_clock_us = read_le<std::uint32_t>(payload, 2 + 88);
      } else if (name == "CSI") {
        reason = read_csi_segment(payload, version, with_csi, f);
        have_csi = reason.empty();
      }
    }
    if (reason.empty() && !have_csi) reason = "frame without a CSI segment";
    if (reason.empty() && !have_basic) reason = "frame without an RxSBasic segment";
    if (!reason.empty()) {
      out.report.drop(reason);
      continue;
    }
    f.transmitter = transmitter_of(frame.subspan(pos));
    f.sequence = sequence_of(frame.subspan(pos));
    out.frames.push_back(std::move(f));
  }
  return out;
}

planned_grid picoscenes_grid(const picoscenes_frame& r) {
  const double carrier = static_cast<double>(r.carrier_hz);
  if (is_mvm(r.device)) {
    const auto format = picoscenes_format(r.packet_format);
    if (const auto plan = format ? mvm_tones(*format, r.bandwidth_mhz, r.num_tones, carrier) : std::nullopt) {
      return {.grid = mvm_frame_grid(*plan, r.num_rx, r.num_tx), .reason = {}};
    }
    return {.grid = std::nullopt,
            .reason = fmt::format("{} {} MHz with {} tones (not a tone plan csipos knows)",
                                  format ? to_string(*format) : fmt::format("packet format {}", r.packet_format), r.bandwidth_mhz, r.num_tones)};
  }
  if (r.bandwidth_mhz != 20 && r.bandwidth_mhz != 40) {
    return {.grid = std::nullopt, .reason = fmt::format("Intel 5300 at {} MHz (not a tone plan csipos knows)", r.bandwidth_mhz)};
  }
  frame_grid g{.numerology = intel5300_numerology(r.bandwidth_mhz == 40, carrier), .destination = {}, .num_rx = r.num_rx, .num_tx = r.num_tx};
  for (const int s : intel5300_subcarriers(r.bandwidth_mhz == 40)) g.destination.push_back(subcarrier_index(s, g.numerology.num_subcarriers));
  return {.grid = std::move(g), .reason = {}};
}

csi_capture import_picoscenes_bytes(std::span<const std::uint8_t> bytes, const picoscenes_import_options& o) {
  const auto parsed = parse_picoscenes(bytes);
  using grid_key = std::tuple<bool, int, int, int, int, int, std::uint64_t>;  // device, format, width, tones, RX, TX, carrier
  grid_cache<grid_key> grids;
  std::vector<decoded_frame> frames(parsed.frames.size());
  // The MVM clock unwrapped over the file's frames that have one (a wrap is 71.6 min), from its
  // first reading.
  wrapping_clock mvm_clock;
  for (std::size_t k = 0; k < parsed.frames.size(); ++k) {
    const auto& r = parsed.frames[k];
    auto& f = frames[k];
    if (r.mvm_clock_us && is_mvm(r.device)) {
      f.time_s = mvm_clock.next(*r.mvm_clock_us) * 1e-6;
    } else {
      f.time_s = static_cast<double>(r.timestamp) * 1e-6;
    }
    f.csi = r.csi;
    const grid_key key{is_mvm(r.device), r.packet_format, r.bandwidth_mhz, r.num_tones, r.num_rx, r.num_tx, r.carrier_hz};
    const auto& g = grids.of(key, [&] { return picoscenes_grid(r); });
    if (g.index < 0) {
      f.drop_reason = g.reason;
    } else if (r.carrier_hz == 0) {
      f.drop_reason = "no carrier frequency (0 Hz) recorded";  // a dataset names its carrier
    } else if (r.subcarrier_offset != 0) {
      f.drop_reason = "tones shifted by a subcarrier offset (not read)";
    } else if (o.source_mac && r.transmitter != o.source_mac) {
      f.drop_reason = "other source MAC";  // before the shape is chosen: another station's frames must not choose it
    } else {
      f.grid = g.index;
    }
  }
  return assemble_capture(grids.grids(), frames, o.shape, parsed.report);
}

csi_capture import_picoscenes(const std::filesystem::path& path, const picoscenes_import_options& options) {
  return import_picoscenes_bytes(io::read_file_bytes(path), options);
}

}  // namespace csipos::capture
