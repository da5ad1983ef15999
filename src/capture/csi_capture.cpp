// SPDX-License-Identifier: MIT
#include "csipos/capture/csi_capture.h"

#include "csipos/core/check.h"
#include "csipos/core/error.h"

#include <fmt/format.h>

#include <algorithm>
#include <fstream>

namespace csipos::capture {

std::size_t import_report::num_dropped() const {
  std::size_t n = 0;
  for (const auto& [reason, count] : dropped) n += count;
  return n;
}

std::string import_report::summary() const {
  std::string s = fmt::format("read {} packet{}, kept {} row{}", packets_read, packets_read == 1 ? "" : "s", rows_kept,
                              rows_kept == 1 ? "" : "s");
  if (dropped.empty()) return s + ", dropped none";
  s += "; dropped:";
  bool first = true;
  for (const auto& [reason, count] : dropped) {
    s += fmt::format("{} {} {}", first ? "" : ",", count, reason);
    first = false;
  }
  return s;
}

void import_report::merge(const import_report& o) {
  packets_read += o.packets_read;
  rows_kept += o.rows_kept;
  for (const auto& [reason, count] : o.dropped) dropped[reason] += count;
}

capture_shape shape_of(const csi_capture& c) {
  return {.num_subcarriers = c.numerology.num_subcarriers, .used_subcarriers = c.numerology.used_subcarriers,
          .num_rx = c.num_rx, .num_tx = c.num_tx, .subcarrier_spacing_hz = c.numerology.subcarrier_spacing_hz};
}

std::string label(const capture_shape& s) {
  const std::string spacing = s.subcarrier_spacing_hz == 312.5e3 ? "" : fmt::format(", {:g} kHz apart", s.subcarrier_spacing_hz / 1e3);
  return fmt::format("{} x {} antennas, W = {} ({} trained tones{})", s.num_rx, s.num_tx, s.num_subcarriers, s.used_subcarriers.size(), spacing);
}

bool shape_selection::matches(const capture_shape& s) const {
  return (!num_rx || *num_rx == s.num_rx) && (!num_tx || *num_tx == s.num_tx) &&
         (!num_tones || static_cast<std::size_t>(*num_tones) == s.used_subcarriers.size());
}

std::string shape_selection::text() const {
  std::string out;
  if (num_rx || num_tx) {
    out = fmt::format("{} x {} antennas", num_rx ? std::to_string(*num_rx) : "any", num_tx ? std::to_string(*num_tx) : "any");
  }
  if (num_tones) out += fmt::format("{}{} trained tones", out.empty() ? "" : ", ", *num_tones);
  return out.empty() ? "any shape" : out;
}

std::optional<capture_shape> select_shape(const std::vector<std::pair<capture_shape, std::size_t>>& shapes,
                                          const shape_selection& selection) {
  // Most rows; of equally many, the most values per row (more antennas or tones); then the first.
  const auto values = [](const capture_shape& s) { return s.used_subcarriers.size() * static_cast<std::size_t>(s.num_rx * s.num_tx); };
  const std::pair<capture_shape, std::size_t>* best = nullptr;
  for (const auto& s : shapes) {
    if (!selection.matches(s.first)) continue;
    if (best == nullptr || s.second > best->second || (s.second == best->second && values(s.first) > values(best->first))) best = &s;
  }
  if (best == nullptr) return std::nullopt;
  return best->first;
}

std::string other_shape_reason(const capture_shape& shape) { return std::string(other_shape_prefix) + label(shape); }

void append_capture(csi_capture& a, const csi_capture& b, const std::string& b_name) {
  if (a.csi.empty()) {  // nothing kept yet: take b's grid and antennas, keep a's counts
    auto report = a.report;
    a = b;
    a.report.merge(report);
    return;
  }
  if (a.numerology.num_subcarriers != b.numerology.num_subcarriers || a.numerology.used_subcarriers != b.numerology.used_subcarriers ||
      a.num_rx != b.num_rx || a.num_tx != b.num_tx || a.numerology.subcarrier_spacing_hz != b.numerology.subcarrier_spacing_hz) {
    raise("'{}' has {} subcarriers and {} x {} antennas; the captures before it have {} and {} x {}", b_name,
          b.numerology.num_subcarriers, b.num_rx, b.num_tx, a.numerology.num_subcarriers, a.num_rx, a.num_tx);
  }
  if (a.numerology.carrier_hz != b.numerology.carrier_hz) {  // one dataset, one carrier: the other's would be mislabelled
    raise("'{}' was captured at {:.3f} GHz, the captures before it at {:.3f} GHz; import each channel on its own", b_name,
          b.numerology.carrier_hz / 1e9, a.numerology.carrier_hz / 1e9);
  }
  a.time_s.insert(a.time_s.end(), b.time_s.begin(), b.time_s.end());
  a.csi.insert(a.csi.end(), b.csi.begin(), b.csi.end());
  a.report.merge(b.report);
}

}  // namespace csipos::capture
