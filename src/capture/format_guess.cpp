// SPDX-License-Identifier: MIT
#include "csipos/capture/format_guess.h"

#include "csipos/capture/feitcsi.h"
#include "csipos/capture/intel5300.h"
#include "csipos/capture/picoscenes.h"
#include "little_endian_impl.h"

#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <string_view>
#include <vector>

namespace csipos::capture {

namespace {

// How much of a file the guess reads: several 5300 records, one FeitCSI header, text lines.
constexpr std::size_t head_bytes = 64 * 1024;

bool is_pcap(std::span<const std::uint8_t> b) {
  if (b.size() < 4) return false;
  const auto m = read_le<std::uint32_t>(b, 0);
  return m == 0xa1b2c3d4u || m == 0xa1b23c4du || m == 0xd4c3b2a1u || m == 0x4d3cb2a1u || m == 0x0a0d0d0au;
}

bool is_picoscenes(std::span<const std::uint8_t> b) { return b.size() >= 8 && read_le<std::uint32_t>(b, 4) == picoscenes_frame_magic; }

// A 5300 log is records of [u16 big-endian length][code][body]; other codes (0xc1) may come
// first, so the first few records are walked to a beamforming one.
bool is_intel5300(std::span<const std::uint8_t> b) {
  std::size_t at = 0;
  for (int record = 0; record < 16 && b.size() - at >= 3; ++record) {
    const std::size_t field_len = static_cast<std::size_t>((b[at] << 8) | b[at + 1]);
    if (field_len < 1 || b.size() - at - 2 < field_len) return false;
    if (b[at + 2] == 0xbb) {
      if (field_len < 21) return false;
      const auto body = b.subspan(at + 3, field_len - 1);
      const int num_rx = body[8], num_tx = body[9];
      const std::size_t len = static_cast<std::size_t>(body[16] | (body[17] << 8));
      return num_rx >= 1 && num_rx <= 3 && num_tx >= 1 && num_tx <= 3 && len == intel5300_csi_bytes(num_rx, num_tx) &&
             body.size() >= 20 + len;
    }
    at += 2 + field_len;
  }
  return false;
}

// FeitCSI's 272-byte header: CSI size, RX and TX counts and tones that agree.
bool is_feitcsi(std::span<const std::uint8_t> b) {
  if (b.size() < feitcsi_header_bytes) return false;
  const auto size = read_le<std::uint32_t>(b, 0);
  const unsigned num_rx = b[46], num_tx = b[47];
  const auto tones = read_le<std::uint32_t>(b, 52);
  return num_rx >= 1 && num_rx <= 8 && num_tx >= 1 && num_tx <= 8 && tones >= 1 && tones <= 4096 && size == 4u * tones * num_rx * num_tx;
}

bool is_esp32(std::span<const std::uint8_t> b) {
  const std::string_view text(reinterpret_cast<const char*>(b.data()), b.size());
  if (text.starts_with("CSI_DATA")) return true;
  return text.find("\nCSI_DATA") != std::string_view::npos;
}

}  // namespace

std::optional<capture_format> guess_capture_format(std::span<const std::uint8_t> head) {
  // The most specific layouts first: a magic number, then records whose fields must agree.
  if (is_pcap(head)) return capture_format::nexmon;
  if (is_picoscenes(head)) return capture_format::picoscenes;
  if (is_feitcsi(head)) return capture_format::feitcsi;
  if (is_intel5300(head)) return capture_format::intel5300;
  if (is_esp32(head)) return capture_format::esp32;
  return std::nullopt;
}

std::string_view display_name(capture_format f) {
  switch (f) {
    case capture_format::nexmon: return "a pcap (Nexmon)";
    case capture_format::intel5300: return "an Intel 5300";
    case capture_format::esp32: return "an ESP32-CSI-Tool";
    case capture_format::feitcsi: return "a FeitCSI";
    case capture_format::picoscenes: return "a PicoScenes";
  }
  return "?";
}

std::optional<capture_format> guess_capture_format(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::vector<std::uint8_t> head(head_bytes);
  in.read(reinterpret_cast<char*>(head.data()), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  return guess_capture_format(head);
}

std::string other_format_hint(capture_format asked, const std::filesystem::path& path) {
  const auto guess = guess_capture_format(path);
  if (!guess || *guess == asked) return {};
  return fmt::format("; '{}' reads as {} capture (csipos import {})", path.string(), display_name(*guess), to_string(*guess));
}

}  // namespace csipos::capture
