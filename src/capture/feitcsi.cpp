// SPDX-License-Identifier: MIT
#include "csipos/capture/feitcsi.h"

#include "csipos/core/error.h"
#include "csipos/io/text_file.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <map>

namespace csipos::capture {

std::string to_string(feitcsi_format f) {
  switch (f) {
    case feitcsi_format::cck: return "CCK";
    case feitcsi_format::legacy_ofdm: return "legacy OFDM";
    case feitcsi_format::ht: return "HT";
    case feitcsi_format::vht: return "VHT";
    case feitcsi_format::he: return "HE";
    case feitcsi_format::eht: return "EHT";
  }
  return "unknown format " + std::to_string(static_cast<int>(f));
}

namespace {

constexpr std::size_t header_bytes = 272;

template <typename T>
T read_le(std::span<const std::uint8_t> b, std::size_t at) {
  static_assert(std::endian::native == std::endian::little, "the files are little-endian, read in place");
  T v;
  std::memcpy(&v, b.data() + at, sizeof v);
  return v;
}

// The tones lo..hi and -hi..-lo, ascending.
void add_band(std::vector<int>& tones, int lo, int hi) {
  for (int s = -hi; s <= -lo; ++s) tones.push_back(s);
  for (int s = lo; s <= hi; ++s) tones.push_back(s);
}

std::vector<int> symmetric(std::initializer_list<int> positive) {
  std::vector<int> out;
  for (const int p : positive) out.push_back(-p), out.push_back(p);
  return out;
}

}  // namespace

std::optional<feitcsi_tone_plan> feitcsi_tones(feitcsi_format format, int width_mhz, int num_subcarriers, double carrier_hz) {
  feitcsi_tone_plan p;
  const double bw = width_mhz * 1e6;
  if (format == feitcsi_format::legacy_ofdm && width_mhz == 20) {
    p.numerology = vht_numerology(bw, carrier_hz);
    add_band(p.reported, 1, 26);
    p.pilots = symmetric({7, 21});
  } else if ((format == feitcsi_format::ht || format == feitcsi_format::vht) && (width_mhz == 20 || width_mhz == 40)) {
    p.numerology = vht_numerology(bw, carrier_hz);
    if (width_mhz == 20) {
      add_band(p.reported, 1, 28);
      p.pilots = symmetric({7, 21});
    } else {
      add_band(p.reported, 2, 58);
      p.pilots = symmetric({11, 25, 53});
    }
  } else if (format == feitcsi_format::vht && (width_mhz == 80 || width_mhz == 160)) {
    p.numerology = vht_numerology(bw, carrier_hz);
    for (const int i : p.numerology.used_subcarriers) p.reported.push_back(subcarrier_number(i, p.numerology.num_subcarriers));
    p.pilots = width_mhz == 80 ? symmetric({11, 39, 75, 103}) : symmetric({25, 53, 89, 117, 139, 167, 203, 231});
  } else if (format == feitcsi_format::he && width_mhz <= 160) {
    p.numerology = he_numerology(bw, carrier_hz);
    for (const int i : p.numerology.used_subcarriers) p.reported.push_back(subcarrier_number(i, p.numerology.num_subcarriers));
    switch (width_mhz) {
      case 20: p.pilots = symmetric({22, 48, 90, 116}); break;
      case 40: p.pilots = symmetric({10, 36, 78, 104, 144, 170, 212, 238}); break;
      case 80: p.pilots = symmetric({24, 92, 158, 226, 266, 334, 400, 468}); break;
      default:  // each HE80 segment's pilots around its own centre at +-512
        for (const int q : {24, 92, 158, 226, 266, 334, 400, 468}) {
          for (const int c : {-512, 512}) p.pilots.push_back(c - q), p.pilots.push_back(c + q);
        }
    }
  } else {
    return std::nullopt;
  }
  if (static_cast<int>(p.reported.size()) != num_subcarriers) return std::nullopt;
  std::sort(p.pilots.begin(), p.pilots.end());
  auto& used = p.numerology.used_subcarriers;
  used.clear();
  for (const int s : p.reported) {
    if (!std::binary_search(p.pilots.begin(), p.pilots.end(), s)) used.push_back(subcarrier_index(s, p.numerology.num_subcarriers));
  }
  p.numerology.cp_length = std::min(p.numerology.cp_length, static_cast<int>(used.size()));
  return p;
}

feitcsi_parse parse_feitcsi(std::span<const std::uint8_t> b) {
  feitcsi_parse out;
  std::size_t at = 0;
  while (at < b.size()) {
    if (b.size() - at < header_bytes) {
      out.report.drop("truncated record at the end of the file");
      break;
    }
    const auto h = b.subspan(at, header_bytes);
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
    if (b.size() - at - header_bytes < size) {
      out.report.drop("truncated record at the end of the file");
      break;
    }
    r.num_subcarriers = static_cast<int>(tones);
    const auto data = b.subspan(at + header_bytes, size);
    r.csi.resize(size / 4);
    for (std::size_t k = 0; k < r.csi.size(); ++k) {
      r.csi[k] = cf32(static_cast<float>(read_le<std::int16_t>(data, 4 * k)), static_cast<float>(read_le<std::int16_t>(data, 4 * k + 2)));
    }
    out.records.push_back(std::move(r));
    at += header_bytes + size;
  }
  return out;
}

namespace {

// A record's grid: its tone plan with, per reported tone, where it goes on the grid (-1: a
// pilot), its shape, how many frames (of the --mac station) have it, and whether it is the
// kept shape. One per (format, width, tones, RX, TX) seen, built once: a record then costs a
// map lookup, not a comparison of tone lists.
struct record_grid {
  feitcsi_tone_plan plan;
  std::vector<int> destination;  // [reported tone] centred index, or -1
  capture_shape shape;
  std::size_t frames = 0;
  bool kept = false;
  std::string other_shape;  // its drop reason when not kept
};

struct grid_key {
  std::uint32_t rate_bits;  // format and width
  int tones, num_rx, num_tx;
  auto operator<=>(const grid_key&) const = default;
};

}  // namespace

csi_capture import_feitcsi_bytes(std::span<const std::uint8_t> bytes, const feitcsi_import_options& o) {
  auto parsed = parse_feitcsi(bytes);
  csi_capture c;
  c.report = parsed.report;
  std::map<grid_key, std::optional<record_grid>> grids;
  std::vector<record_grid*> grid_of;  // [record]; nullptr: no known tone plan
  std::vector<record_grid*> first_seen;
  for (const auto& r : parsed.records) {
    const grid_key key{.rate_bits = r.rate_flags & 0x3f00u, .tones = r.num_subcarriers, .num_rx = r.num_rx, .num_tx = r.num_tx};
    auto [it, fresh] = grids.try_emplace(key);
    if (fresh) {
      if (auto plan = feitcsi_tones(r.format(), r.width_mhz(), r.num_subcarriers, o.carrier_hz)) {
        record_grid g;
        g.shape = {.num_subcarriers = plan->numerology.num_subcarriers, .used_subcarriers = plan->numerology.used_subcarriers,
                   .num_rx = r.num_rx, .num_tx = r.num_tx, .subcarrier_spacing_hz = plan->numerology.subcarrier_spacing_hz};
        for (const int s : plan->reported) {
          const bool pilot = std::binary_search(plan->pilots.begin(), plan->pilots.end(), s);
          g.destination.push_back(pilot ? -1 : subcarrier_index(s, plan->numerology.num_subcarriers));
        }
        g.plan = std::move(*plan);
        g.other_shape = other_shape_reason(g.shape);
        it->second = std::move(g);
        first_seen.push_back(&*it->second);
      }
    }
    record_grid* grid = it->second ? &*it->second : nullptr;
    grid_of.push_back(grid);
    // The shapes of the frames --mac keeps: another station's frames must not choose it.
    if (grid != nullptr && (!o.source_mac || r.source_mac == *o.source_mac)) ++grid->frames;
  }
  // Grids of one shape (HT20 and VHT20 both have 56 tones) count together.
  std::vector<std::pair<capture_shape, std::size_t>> shapes;
  for (const auto* g : first_seen) {
    if (g->frames == 0) continue;  // only other stations' frames have it
    const auto e = std::find_if(shapes.begin(), shapes.end(), [&](const auto& x) { return x.first == g->shape; });
    if (e == shapes.end()) shapes.emplace_back(g->shape, g->frames);
    else e->second += g->frames;
  }
  const auto kept = select_shape(shapes, o.shape);
  for (auto* g : first_seen) g->kept = kept && g->shape == *kept;
  std::size_t kept_rows = 0;
  for (const auto* g : grid_of) kept_rows += g != nullptr && g->kept ? 1 : 0;
  // The FTM clock unwrapped over every frame (a wrap is 13.4 s: the dropped frames between kept
  // ones still count them), from the first frame's reading, so consecutive files line up.
  std::vector<double> time_s(parsed.records.size());
  double unwrapped = parsed.records.empty() ? 0.0 : static_cast<double>(parsed.records[0].ftm_clock);
  for (std::size_t k = 0; k < parsed.records.size(); ++k) {
    if (k > 0) unwrapped += static_cast<double>(static_cast<std::uint32_t>(parsed.records[k].ftm_clock - parsed.records[k - 1].ftm_clock));
    time_s[k] = unwrapped / 320e6;
  }
  for (std::size_t k = 0; k < parsed.records.size(); ++k) {
    const auto& r = parsed.records[k];
    const auto* grid = grid_of[k];
    if (grid == nullptr) {
      c.report.drop(fmt::format("{} {} MHz with {} tones (not a tone plan csipos knows)", to_string(r.format()), r.width_mhz(), r.num_subcarriers));
      continue;
    }
    if (o.source_mac && r.source_mac != *o.source_mac) {
      c.report.drop("other source MAC");
      continue;
    }
    if (!grid->kept) {
      c.report.drop(grid->other_shape);
      continue;
    }
    if (c.time_s.empty()) {
      c.numerology = grid->plan.numerology;
      c.num_rx = r.num_rx;
      c.num_tx = r.num_tx;
      c.csi.reserve(kept_rows * c.row_size());
      c.time_s.reserve(kept_rows);
    }
    c.time_s.push_back(time_s[k]);
    const std::size_t mr = static_cast<std::size_t>(r.num_rx), mt = static_cast<std::size_t>(r.num_tx), pairs = mr * mt;
    const std::size_t row0 = c.csi.size(), k_count = grid->destination.size();
    c.csi.resize(row0 + c.row_size());
    cf32* row = c.csi.data() + row0;
    for (std::size_t p = 0; p < pairs; ++p) {  // pair p = rx * MT + tx, as stored and as the row lays out [W, MR, MT]
      const cf32* from = r.csi.data() + p * k_count;
      for (std::size_t t = 0; t < k_count; ++t) {
        const int i = grid->destination[t];
        if (i >= 0) row[static_cast<std::size_t>(i) * pairs + p] = from[t];
      }
    }
    ++c.report.rows_kept;
  }
  return c;
}

csi_capture import_feitcsi(const std::filesystem::path& path, const feitcsi_import_options& options) {
  return import_feitcsi_bytes(io::read_file_bytes(path), options);
}

}  // namespace csipos::capture
