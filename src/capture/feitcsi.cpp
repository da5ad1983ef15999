// SPDX-License-Identifier: MIT
#include "csipos/capture/feitcsi.h"

#include "csipos/core/error.h"
#include "csipos/io/text_file.h"
#include "csipos/capture/frame_assembly.h"
#include "csipos/capture/wrapping_clock.h"
#include "little_endian_impl.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <map>

namespace csipos::capture {

feitcsi_parse parse_feitcsi(std::span<const std::uint8_t> b) {
  feitcsi_parse out;
  std::size_t at = 0;
  while (at < b.size()) {
    if (b.size() - at < feitcsi_header_bytes) {
      out.report.drop("truncated record at the end of the file");
      break;
    }
    const auto h = b.subspan(at, feitcsi_header_bytes);
    ++out.report.packets_read;
    feitcsi_record r;
    const auto size = read_le<std::uint32_t>(h, 0);
    r.ftm_clock = read_le<std::uint32_t>(h, 8);
    r.host_time_us = read_le<std::uint64_t>(h, 12);
    r.num_rx = h[46];
    r.num_tx = h[47];
    const auto tones = read_le<std::uint32_t>(h, 52);
    r.rssi_1 = read_le<std::uint32_t>(h, 60);
    r.rssi_2 = read_le<std::uint32_t>(h, 64);
    std::memcpy(r.source_mac.data(), h.data() + 68, 6);
    r.rate_flags = read_le<std::uint32_t>(h, 92);
    // Sizes that disagree are a damaged header: where the next record starts is then unknown.
    if (r.num_rx < 1 || r.num_rx > 8 || r.num_tx < 1 || r.num_tx > 8 || tones < 1 || tones > 4096 ||
        size != 4u * tones * static_cast<std::uint32_t>(r.num_rx * r.num_tx)) {
      out.report.drop("damaged header (sizes disagree); the rest of the file is unread");
      break;
    }
    if (b.size() - at - feitcsi_header_bytes < size) {
      out.report.drop("truncated record at the end of the file");
      break;
    }
    r.num_subcarriers = static_cast<int>(tones);
    const auto data = b.subspan(at + feitcsi_header_bytes, size);
    r.csi.resize(size / 4);
    decode_int16_pairs(data, r.csi);
    out.records.push_back(std::move(r));
    at += feitcsi_header_bytes + size;
  }
  return out;
}

namespace {

struct grid_key {
  std::uint32_t rate_bits;  // format and width
  int tones, num_rx, num_tx;
  auto operator<=>(const grid_key&) const = default;
};

}  // namespace

frame_grid mvm_frame_grid(const mvm_tone_plan& plan, int num_rx, int num_tx) {
  frame_grid g{.numerology = plan.numerology, .destination = {}, .num_rx = num_rx, .num_tx = num_tx};
  for (const int s : plan.reported) {
    const bool untrained = s == padding_entry || std::binary_search(plan.pilots.begin(), plan.pilots.end(), s);
    g.destination.push_back(untrained ? -1 : subcarrier_index(s, plan.numerology.num_subcarriers));
  }
  return g;
}

planned_grid feitcsi_grid(const feitcsi_record& r, double carrier_hz) {
  if (const auto plan = mvm_tones(r.format(), r.width_mhz(), r.num_subcarriers, carrier_hz)) {
    return {.grid = mvm_frame_grid(*plan, r.num_rx, r.num_tx), .reason = {}};
  }
  return {.grid = std::nullopt,
          .reason = fmt::format("{} {} MHz with {} tones (not a tone plan csipos knows)", to_string(r.format()), r.width_mhz(), r.num_subcarriers)};
}

csi_capture import_feitcsi_bytes(std::span<const std::uint8_t> bytes, const feitcsi_import_options& o) {
  const auto parsed = parse_feitcsi(bytes);
  grid_cache<grid_key> grids;  // one per (format, width, tones, RX, TX) seen
  std::vector<decoded_frame> frames(parsed.records.size());
  // The FTM clock unwrapped over every frame (a wrap is 13.4 s: the dropped frames between kept
  // ones still count them), from the first frame's reading, so consecutive files line up.
  wrapping_clock ftm;
  for (std::size_t k = 0; k < parsed.records.size(); ++k) {
    const auto& r = parsed.records[k];
    auto& f = frames[k];
    f.time_s = ftm.next(r.ftm_clock) / 320e6;
    f.csi = r.csi;
    const grid_key key{.rate_bits = r.rate_flags & 0x3f00u, .tones = r.num_subcarriers, .num_rx = r.num_rx, .num_tx = r.num_tx};
    const auto& g = grids.of(key, [&] { return feitcsi_grid(r, o.carrier_hz); });
    if (g.index < 0) {
      f.drop_reason = g.reason;
    } else if (o.source_mac && r.source_mac != *o.source_mac) {
      f.drop_reason = "other source MAC";  // counted before the shape is chosen: another station's frames must not choose it
    } else {
      f.grid = g.index;
    }
  }
  return assemble_capture(grids.grids(), frames, o.shape, parsed.report);
}

csi_capture import_feitcsi(const std::filesystem::path& path, const feitcsi_import_options& options) {
  return import_feitcsi_bytes(io::read_file_bytes(path), options);
}

}  // namespace csipos::capture
