// SPDX-License-Identifier: MIT
#include "csipos/capture/ground_truth.h"

#include "csipos/core/check.h"
#include "csipos/core/error.h"
#include "csipos/capture/csv_table.h"

#include <algorithm>
#include <numeric>

namespace csipos::capture {

ground_truth read_ground_truth(const std::filesystem::path& path, const ground_truth_format& f) {
  if (!(f.time_unit_s > 0.0)) raise("ground_truth_format::time_unit_s = {}; must be > 0", f.time_unit_s);
  if (!(f.position_unit_m > 0.0)) raise("ground_truth_format::position_unit_m = {}; must be > 0", f.position_unit_m);
  const auto t = read_csv_table(path);
  std::vector<std::size_t> cols{t.column(f.time_column), t.column(f.x_column), t.column(f.y_column)};
  if (!f.z_column.empty()) cols.push_back(t.column(f.z_column));
  ground_truth g;
  g.num_dims = f.z_column.empty() ? 2 : 3;
  const auto d = static_cast<std::size_t>(g.num_dims);
  std::vector<std::size_t> order(t.rows.size());
  std::vector<double> times(t.rows.size());
  for (std::size_t r = 0; r < t.rows.size(); ++r) times[r] = t.number(r, cols[0]) * f.time_unit_s;
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return times[a] < times[b]; });
  for (std::size_t i = 0; i < order.size(); ++i) {
    const std::size_t r = order[i];
    if (i > 0 && times[r] == g.time_s.back()) {
      raise("'{}' line {}: time {} repeats an earlier row", path.string(), t.line_numbers[r], t.rows[r][cols[0]]);
    }
    g.time_s.push_back(times[r]);
    for (std::size_t a = 0; a < d; ++a) g.positions.push_back(t.number(r, cols[1 + a]) * f.position_unit_m);
  }
  if (g.time_s.size() < 2) raise("'{}' has {} ground-truth rows; alignment needs at least 2", path.string(), g.time_s.size());
  return g;
}

alignment align_to_ground_truth(const std::vector<double>& csi_time_s, const ground_truth& g, const alignment_config& c) {
  if (!(c.max_gap_s > 0.0)) raise("alignment_config::max_gap_s = {}; must be > 0", c.max_gap_s);
  CSIPOS_CHECK(g.time_s.size() >= 2);
  const auto d = static_cast<std::size_t>(g.num_dims);
  alignment a;
  for (std::size_t i = 0; i < csi_time_s.size(); ++i) {
    double t = csi_time_s[i] + c.clock_offset_s;
    // A capture's clock has a resolution: pcap keeps microseconds, so a frame logged at the
    // ground truth's first or last instant may read up to 1 us outside it. Still covered.
    constexpr double clock_resolution_s = 1e-6;
    if (t < g.time_s.front() && t >= g.time_s.front() - clock_resolution_s) t = g.time_s.front();
    if (t > g.time_s.back() && t <= g.time_s.back() + clock_resolution_s) t = g.time_s.back();
    if (!(t >= g.time_s.front() && t <= g.time_s.back())) {
      ++a.outside_coverage;
      continue;
    }
    // First sample at or after t; interpolate between it and the one before.
    auto hi = static_cast<std::size_t>(std::lower_bound(g.time_s.begin(), g.time_s.end(), t) - g.time_s.begin());
    if (hi == 0) hi = 1;
    const std::size_t lo = hi - 1;
    const double span = g.time_s[hi] - g.time_s[lo];
    if (span > c.max_gap_s + clock_resolution_s) {  // samples exactly --max-gap-s apart, as rounded, are no gap
      ++a.in_gaps;
      continue;
    }
    const double w = (t - g.time_s[lo]) / span;
    a.rows.push_back(i);
    for (std::size_t k = 0; k < d; ++k) {
      a.positions.push_back((1.0 - w) * g.positions[lo * d + k] + w * g.positions[hi * d + k]);
    }
  }
  return a;
}

csi_capture select_rows(const csi_capture& c, const std::vector<std::size_t>& keep) {
  csi_capture out;
  out.numerology = c.numerology;
  out.num_rx = c.num_rx;
  out.num_tx = c.num_tx;
  out.report = c.report;
  const std::size_t row = c.row_size();
  out.time_s.reserve(keep.size());
  out.csi.reserve(keep.size() * row);
  for (const auto r : keep) {
    CSIPOS_CHECK(r < c.num_rows());
    out.time_s.push_back(c.time_s[r]);
    out.csi.insert(out.csi.end(), c.csi.begin() + static_cast<std::ptrdiff_t>(r * row),
                   c.csi.begin() + static_cast<std::ptrdiff_t>((r + 1) * row));
  }
  out.report.rows_kept = keep.size();
  return out;
}

}  // namespace csipos::capture
