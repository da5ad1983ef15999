// SPDX-License-Identifier: MIT
#include "csipos/capture/record_stream.h"

#include "csipos/core/error.h"
#include "csipos/capture/feitcsi.h"
#include "csipos/capture/picoscenes.h"
#include "little_endian_impl.h"

#include <fmt/format.h>

#include <cmath>
#include <cstring>

namespace csipos::capture {

const char* to_string(record_format f) { return f == record_format::feitcsi ? "feitcsi" : "picoscenes"; }

record_format record_format_from_string(const std::string& name) {
  if (name == "feitcsi") return record_format::feitcsi;
  if (name == "picoscenes") return record_format::picoscenes;
  raise("unknown record format '{}'; must be feitcsi or picoscenes", name);
}

std::size_t record_length(record_format format, std::span<const std::uint8_t> b) {
  if (format == record_format::feitcsi) {
    if (b.size() < feitcsi_header_bytes) return 0;
    const std::uint32_t size = read_le<std::uint32_t>(b, 0), tones = read_le<std::uint32_t>(b, 52);
    const std::uint32_t pairs = static_cast<std::uint32_t>(b[46]) * b[47];
    if (b[46] < 1 || b[47] < 1 || b[46] > 8 || b[47] > 8) {
      raise("FeitCSI record header: {} RX x {} TX antennas; a record has 1..8 of each; the rest of the stream is unreadable", b[46], b[47]);
    }
    if (tones < 1 || tones > 4096 || size != 4u * tones * pairs) {
      raise("damaged FeitCSI record header (sizes disagree); the rest of the stream is unreadable");
    }
    return b.size() - feitcsi_header_bytes < size ? 0 : feitcsi_header_bytes + size;
  }
  if (b.size() < 8) return 0;
  const std::size_t length = read_le<std::uint32_t>(b, 0);
  if (length < 7 || read_le<std::uint32_t>(b, 4) != picoscenes_frame_magic) raise("not a PicoScenes frame (wrong magic); the rest of the stream is unreadable");
  return b.size() - 4 < length ? 0 : 4 + length;
}

std::optional<double> record_clock::next(std::span<const std::uint8_t> record) {
  std::optional<std::uint32_t> reading;
  double scale = 1e-6;
  if (format_ == record_format::feitcsi) {
    if (record.size() < feitcsi_header_bytes) return std::nullopt;
    reading = read_le<std::uint32_t>(record, 8);
    scale = 1.0 / 320e6;
  } else {
    const auto p = parse_picoscenes(record, /*with_csi=*/false);  // the clock only: the decoder reads the CSI
    if (p.frames.empty()) return std::nullopt;
    const auto& f = p.frames[0];
    if (!f.mvm_clock_us) return static_cast<double>(f.timestamp) * 1e-6;  // RxSBasic's 64-bit us: no wrap
    reading = *f.mvm_clock_us;
  }
  return clock_.next(*reading) * scale;
}

record_decoder::record_decoder(record_format format, const ofdm_numerology& grid, int num_rx, int num_tx, bool carrier_known)
    : format_(format),
      target_(grid),
      carrier_known_(carrier_known),
      target_shape_{.num_subcarriers = grid.num_subcarriers, .used_subcarriers = grid.used_subcarriers, .num_rx = num_rx,
                    .num_tx = num_tx, .subcarrier_spacing_hz = grid.subcarrier_spacing_hz} {}

const planned_grid& record_decoder::grid_of(const grid_key& key, const std::function<planned_grid()>& make) {
  auto [it, fresh] = grids_.try_emplace(key);
  auto& g = it->second;
  if (fresh) {
    g = make();
    const double carrier_hz = std::get<5>(key);
    if (g.grid && shape_of(*g.grid) != target_shape_) {
      g = {.grid = std::nullopt, .reason = other_shape_reason(shape_of(*g.grid)) + " (the networks': " + label(target_shape_) + ")"};
    } else if (g.grid && carrier_known_ && std::abs(carrier_hz - target_.carrier_hz) > 1e3) {
      g = {.grid = std::nullopt,
           .reason = fmt::format("another carrier: {:g} MHz (the networks': {:g} MHz)", carrier_hz / 1e6, target_.carrier_hz / 1e6)};
    }
  }
  return g;
}

std::nullopt_t record_decoder::dropped(std::string_view reason) {
  report_.drop(reason);
  return std::nullopt;
}

std::optional<nexmon_row> record_decoder::decode(std::span<const std::uint8_t> record, double time_s) {
  ++report_.packets_read;
  ++sequence_;
  nexmon_row row;
  row.time_s = time_s;
  row.sequence = sequence_;
  // The parse holds the record's CSI until it is placed on the grid.
  feitcsi_parse feit;
  picoscenes_parse pico;
  std::span<const cf32> reported;
  const planned_grid* grid = nullptr;
  if (format_ == record_format::feitcsi) {
    feit = parse_feitcsi(record);
    if (feit.records.size() != 1) return dropped(feit.report.dropped.empty() ? "damaged record" : feit.report.dropped.begin()->first);
    const auto& r = feit.records[0];
    row.source_mac = r.source_mac;
    reported = r.csi;
    grid = &grid_of({static_cast<int>(r.rate_flags & 0x3f00u), r.width_mhz(), r.num_subcarriers, r.num_rx, r.num_tx, target_.carrier_hz},
                    [&] { return feitcsi_grid(r, target_.carrier_hz); });
  } else {
    pico = parse_picoscenes(record);
    if (pico.frames.size() != 1) return dropped(pico.report.dropped.empty() ? "damaged frame" : pico.report.dropped.begin()->first);
    const auto& f = pico.frames[0];
    if (f.subcarrier_offset != 0) return dropped("tones shifted by a subcarrier offset (not read)");
    if (f.transmitter) row.source_mac = *f.transmitter;
    if (f.sequence) row.sequence = *f.sequence;
    reported = f.csi;
    const bool mvm = f.device == picoscenes_device::ax200 || f.device == picoscenes_device::ax210;
    grid = &grid_of({mvm ? 100 + f.packet_format : -1, f.bandwidth_mhz, f.num_tones, f.num_rx, f.num_tx, static_cast<double>(f.carrier_hz)},
                    [&] { return picoscenes_grid(f); });
  }
  if (!grid->grid) return dropped(grid->reason);
  const auto& g = *grid->grid;
  row.csi.assign(static_cast<std::size_t>(target_.num_subcarriers * g.num_rx * g.num_tx), cf32{});
  place_on_grid(g, reported, row.csi.data());
  ++report_.rows_kept;
  return row;
}

}  // namespace csipos::capture
