// SPDX-License-Identifier: MIT
#include "csipos/capture/frame_assembly.h"

#include <fmt/format.h>

#include <algorithm>
#include <map>

namespace csipos::capture {

capture_shape shape_of(const frame_grid& g) {
  return {.num_subcarriers = g.numerology.num_subcarriers, .used_subcarriers = g.numerology.used_subcarriers,
          .num_rx = g.num_rx, .num_tx = g.num_tx, .subcarrier_spacing_hz = g.numerology.subcarrier_spacing_hz};
}

void place_on_grid(const frame_grid& g, std::span<const cf32> reported, cf32* row) {
  const std::size_t pairs = static_cast<std::size_t>(g.num_rx * g.num_tx), entries = g.destination.size();
  const cf32* from = reported.data();
  const int* to = g.destination.data();
  if (pairs == 2) {  // the AX200/AX210's 2 x 1: both pairs of a tone written together
    for (std::size_t t = 0; t < entries; ++t) {
      if (const int i = to[t]; i >= 0) {
        row[2 * static_cast<std::size_t>(i)] = from[t];
        row[2 * static_cast<std::size_t>(i) + 1] = from[entries + t];
      }
    }
    return;
  }
  for (std::size_t p = 0; p < pairs; ++p) {  // pair p = rx * MT + tx, as stored and as the row lays out [W, MR, MT]
    for (std::size_t t = 0; t < entries; ++t) {
      if (const int i = to[t]; i >= 0) row[static_cast<std::size_t>(i) * pairs + p] = from[p * entries + t];
    }
  }
}

csi_capture assemble_capture(const std::vector<frame_grid>& grids, std::span<const decoded_frame> frames,
                             const shape_selection& selection, import_report report) {
  std::vector<std::size_t> frames_on(grids.size(), 0);
  for (const auto& f : frames) {
    if (f.grid >= 0) ++frames_on[static_cast<std::size_t>(f.grid)];
  }
  std::vector<capture_shape> shape(grids.size());
  std::vector<std::pair<capture_shape, std::size_t>> shapes;  // in the order first seen
  for (std::size_t g = 0; g < grids.size(); ++g) {
    shape[g] = shape_of(grids[g]);
    if (frames_on[g] == 0) continue;
    const auto e = std::find_if(shapes.begin(), shapes.end(), [&](const auto& x) { return x.first == shape[g]; });
    if (e == shapes.end()) shapes.emplace_back(shape[g], frames_on[g]);
    else e->second += frames_on[g];
  }
  const auto kept = select_shape(shapes, selection);
  // Of the kept shape, one carrier: a capture that hopped channels must not mix them.
  std::vector<bool> kept_grid(grids.size(), false);
  std::map<double, std::size_t> frames_at;
  for (std::size_t g = 0; g < grids.size(); ++g) {
    if (kept && shape[g] == *kept) frames_at[grids[g].numerology.carrier_hz] += frames_on[g];
  }
  double carrier = 0.0;
  std::size_t most = 0;
  for (const auto& [hz, n] : frames_at) {
    if (n > most) carrier = hz, most = n;
  }
  std::vector<std::string> reason(grids.size());
  for (std::size_t g = 0; g < grids.size(); ++g) {
    if (kept && shape[g] == *kept) {
      kept_grid[g] = grids[g].numerology.carrier_hz == carrier;
      if (!kept_grid[g]) reason[g] = fmt::format("another carrier: {:g} MHz", grids[g].numerology.carrier_hz / 1e6);
    } else {
      reason[g] = other_shape_reason(shape[g]);
    }
  }
  csi_capture c;
  c.report = std::move(report);
  const auto first = std::find_if(frames.begin(), frames.end(), [&](const auto& f) { return f.grid >= 0 && kept_grid[static_cast<std::size_t>(f.grid)]; });
  if (first != frames.end()) {
    const auto& g = grids[static_cast<std::size_t>(first->grid)];
    c.numerology = g.numerology;
    c.num_rx = g.num_rx;
    c.num_tx = g.num_tx;
    c.time_s.reserve(most);
    c.csi.reserve(most * c.row_size());
  }
  for (const auto& f : frames) {
    if (f.grid < 0) {
      c.report.drop(f.drop_reason);
      continue;
    }
    const auto gi = static_cast<std::size_t>(f.grid);
    if (!kept_grid[gi]) {
      c.report.drop(reason[gi]);
      continue;
    }
    const std::size_t row0 = c.csi.size();
    c.csi.resize(row0 + c.row_size());
    place_on_grid(grids[gi], f.csi, c.csi.data() + row0);
    c.time_s.push_back(f.time_s);
    ++c.report.rows_kept;
  }
  return c;
}

}  // namespace csipos::capture
