// SPDX-License-Identifier: MIT
#include "csipos/capture/match.h"

#include "csipos/core/check.h"
#include "csipos/core/error.h"
#include "csipos/io/dataset.h"

#include <algorithm>
#include <cmath>
#include <tuple>
#include <unordered_map>

namespace csipos::capture {

namespace {

struct cell_hash {
  std::size_t operator()(const std::array<long, 3>& c) const {
    return static_cast<std::size_t>(c[0] * 73856093L ^ c[1] * 19349663L ^ c[2] * 83492791L);
  }
};

}  // namespace

std::vector<std::pair<std::size_t, std::size_t>> match_positions(std::span<const double> a, std::span<const double> b,
                                                                 int num_dims, double max_dist_m) {
  if (!(max_dist_m > 0.0)) raise("match: max distance = {} m; must be > 0", max_dist_m);
  const auto d = static_cast<std::size_t>(num_dims);
  CSIPOS_CHECK(d >= 1 && d <= 3 && a.size() % d == 0 && b.size() % d == 0);
  const std::size_t na = a.size() / d, nb = b.size() / d;
  const auto cell_of = [&](std::span<const double> p) {
    std::array<long, 3> c{0, 0, 0};
    for (std::size_t k = 0; k < d; ++k) c[k] = static_cast<long>(std::floor(p[k] / max_dist_m));
    return c;
  };
  std::unordered_map<std::array<long, 3>, std::vector<std::size_t>, cell_hash> index;
  for (std::size_t j = 0; j < nb; ++j) index[cell_of(b.subspan(j * d, d))].push_back(j);
  // Every candidate pair within the distance: neighbouring cells only (3^D of them).
  std::vector<std::tuple<double, std::size_t, std::size_t>> candidates;
  for (std::size_t i = 0; i < na; ++i) {
    const auto p = a.subspan(i * d, d);
    const auto c = cell_of(p);
    for (long dx = -1; dx <= 1; ++dx) {
      for (long dy = d >= 2 ? -1 : 0; dy <= (d >= 2 ? 1 : 0); ++dy) {
        for (long dz = d >= 3 ? -1 : 0; dz <= (d >= 3 ? 1 : 0); ++dz) {
          const auto it = index.find({c[0] + dx, c[1] + dy, c[2] + dz});
          if (it == index.end()) continue;
          for (const auto j : it->second) {
            double s = 0.0;
            for (std::size_t k = 0; k < d; ++k) s += (p[k] - b[j * d + k]) * (p[k] - b[j * d + k]);
            if (s <= max_dist_m * max_dist_m) candidates.emplace_back(std::sqrt(s), i, j);
          }
        }
      }
    }
  }
  std::sort(candidates.begin(), candidates.end());
  std::vector<std::uint8_t> used_a(na, 0), used_b(nb, 0);
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (const auto& [dist, i, j] : candidates) {
    if (used_a[i] || used_b[j]) continue;
    used_a[i] = used_b[j] = 1;
    pairs.emplace_back(i, j);
  }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

match_report match_datasets(const std::vector<std::filesystem::path>& inputs, const std::filesystem::path& out,
                            double max_dist_m) {
  if (inputs.size() < 2) raise("matching needs at least two datasets, got {}", inputs.size());
  std::vector<io::dataset_reader> readers;
  for (const auto& p : inputs) readers.emplace_back(p);
  const auto& h0 = readers[0].header();
  for (std::size_t k = 1; k < readers.size(); ++k) {
    const auto& h = readers[k].header();
    if (h.numerology.num_subcarriers != h0.numerology.num_subcarriers ||
        h.numerology.used_subcarriers != h0.numerology.used_subcarriers || h.num_dims != h0.num_dims) {
      raise("'{}' does not fit '{}': {} vs {} subcarriers ({} vs {} trained), {}-D vs {}-D positions",
            inputs[k].string(), inputs[0].string(), h.numerology.num_subcarriers, h0.numerology.num_subcarriers,
            h.numerology.used_subcarriers.size(), h0.numerology.used_subcarriers.size(), h.num_dims, h0.num_dims);
    }
    // The output has one header: what differs here would be lost, and the other campaign's
    // difference with it (another room, another channel).
    if (h.numerology.subcarrier_spacing_hz != h0.numerology.subcarrier_spacing_hz || h.numerology.carrier_hz != h0.numerology.carrier_hz) {
      raise("'{}' does not fit '{}': {:.3f} vs {:.3f} GHz, tones {:g} vs {:g} kHz apart (another channel or format)", inputs[k].string(),
            inputs[0].string(), h.numerology.carrier_hz / 1e9, h0.numerology.carrier_hz / 1e9, h.numerology.subcarrier_spacing_hz / 1e3,
            h0.numerology.subcarrier_spacing_hz / 1e3);
    }
    if (io::other_scenario(h.scenario, h0.scenario)) {
      raise("'{}' is scenario '{}', '{}' is '{}': another room", inputs[k].string(), h.scenario, inputs[0].string(), h0.scenario);
    }
    if (io::other_area(h.area_min_m, h.area_max_m, h0.area_min_m, h0.area_max_m)) {
      raise("'{}' and '{}' have different target areas: another room or another frame", inputs[k].string(), inputs[0].string());
    }
  }
  // The output's APs are the inputs' in order; their names identify them from here on (models,
  // predictions, live reports), so two inputs may not share one.
  std::vector<std::pair<std::string, std::size_t>> names;  // (AP name, input)
  for (std::size_t k = 0; k < readers.size(); ++k) {
    for (std::size_t b = 0; b < readers[k].header().aps.size(); ++b) {
      const auto name = io::ap_name(readers[k].header(), b);
      for (const auto& [seen, k0] : names) {
        if (seen == name) {
          raise("'{}' and '{}' both have an AP named '{}'; import each campaign with its own --ap-name (names identify APs)",
                inputs[k0].string(), inputs[k].string(), name);
        }
      }
      names.emplace_back(name, k);
    }
  }
  const auto d = static_cast<std::size_t>(h0.num_dims);
  match_report report;
  std::vector<std::vector<double>> positions;
  for (const auto& r : readers) {
    positions.push_back(r.read_positions());
    report.rows_in.push_back(r.num_samples());
  }
  // rows[k][m]: row of input k in output row m.
  std::vector<std::vector<std::size_t>> rows(readers.size());
  rows[0].resize(readers[0].num_samples());
  for (std::size_t i = 0; i < rows[0].size(); ++i) rows[0][i] = i;
  for (std::size_t k = 1; k < readers.size(); ++k) {
    std::vector<double> ref;
    for (const auto i : rows[0]) ref.insert(ref.end(), positions[0].begin() + static_cast<std::ptrdiff_t>(i * d),
                                            positions[0].begin() + static_cast<std::ptrdiff_t>((i + 1) * d));
    const auto pairs = match_positions(ref, positions[k], h0.num_dims, max_dist_m);
    std::vector<std::vector<std::size_t>> next(readers.size());
    for (const auto& [m, j] : pairs) {
      for (std::size_t q = 0; q < k; ++q) next[q].push_back(rows[q][m]);
      next[k].push_back(j);
    }
    rows = std::move(next);
  }
  const std::size_t n = rows[0].size();
  if (n == 0) raise("no samples of '{}' and '{}' are within {} m of each other", inputs[0].string(), inputs[1].string(), max_dist_m);
  io::dataset_header h = h0;
  h.aps.clear();
  h.has_valid = false;
  h.has_time = h0.has_time;
  h.created_by = "csipos match";
  for (const auto& r : readers) {
    for (const auto& ap : r.header().aps) h.aps.push_back(ap);
    h.has_valid = h.has_valid || r.header().has_valid;
  }
  io::dataset_writer w(out, h);
  double sum = 0.0;
  constexpr std::size_t block = 512;
  // Matched rows follow the tracks, so each input's rows come in runs: read them a window of
  // consecutive rows at a time (one HDF5 read per window, not per row) and reuse the window
  // while the rows fall inside it.
  constexpr std::size_t window = 256;
  struct row_window {
    std::size_t first = 0;
    io::dataset_chunk rows;
  };
  std::vector<row_window> windows(readers.size());
  const auto row_of = [&](std::size_t k, std::size_t row) -> std::pair<const io::dataset_chunk*, std::size_t> {
    auto& win = windows[k];
    if (win.rows.num_samples == 0 || row < win.first || row >= win.first + win.rows.num_samples) {
      win.first = row;
      win.rows = readers[k].read(row, window);
    }
    return {&win.rows, row - win.first};
  };
  for (std::size_t first = 0; first < n; first += block) {
    const std::size_t m = std::min(block, n - first);
    auto chunk = io::make_chunk(h, m);
    std::size_t ap_out = 0;
    for (std::size_t k = 0; k < readers.size(); ++k) {
      const auto& hk = readers[k].header();
      for (std::size_t i = 0; i < m; ++i) {
        const auto [src_chunk, r] = row_of(k, rows[k][first + i]);
        for (std::size_t b = 0; b < hk.aps.size(); ++b) {
          const std::size_t size = src_chunk->csi[b].size() / src_chunk->num_samples;
          std::copy_n(src_chunk->csi[b].begin() + static_cast<std::ptrdiff_t>(r * size), size,
                      chunk.csi[ap_out + b].begin() + static_cast<std::ptrdiff_t>(i * size));
          if (h.has_valid) chunk.valid[ap_out + b][i] = hk.has_valid ? src_chunk->valid[b][r] : std::uint8_t{1};
        }
        if (k == 0 && h.has_time) chunk.time_s[i] = src_chunk->time_s[r];
        for (std::size_t a = 0; a < d; ++a) {
          chunk.positions[i * d + a] += src_chunk->positions[r * d + a] / static_cast<double>(readers.size());
        }
      }
      ap_out += hk.aps.size();
    }
    for (std::size_t i = 0; i < m; ++i) {
      for (std::size_t k = 1; k < readers.size(); ++k) {
        double s = 0.0;
        for (std::size_t a = 0; a < d; ++a) {
          const double e = positions[0][rows[0][first + i] * d + a] - positions[k][rows[k][first + i] * d + a];
          s += e * e;
        }
        report.max_distance_m = std::max(report.max_distance_m, std::sqrt(s));
        sum += std::sqrt(s);
      }
    }
    w.append(chunk);
  }
  w.commit();
  report.rows_out = n;
  report.mean_distance_m = sum / static_cast<double>(n * (readers.size() - 1));
  return report;
}

}  // namespace csipos::capture
