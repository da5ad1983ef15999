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

void append_capture(csi_capture& a, const csi_capture& b, const std::string& b_name) {
  if (a.csi.empty()) {  // nothing kept yet: take b's grid and antennas, keep a's counts
    auto report = a.report;
    a = b;
    a.report.merge(report);
    return;
  }
  if (a.numerology.num_subcarriers != b.numerology.num_subcarriers || a.numerology.used_subcarriers != b.numerology.used_subcarriers ||
      a.num_rx != b.num_rx || a.num_tx != b.num_tx) {
    raise("'{}' has {} subcarriers and {} x {} antennas; the captures before it have {} and {} x {}", b_name,
          b.numerology.num_subcarriers, b.num_rx, b.num_tx, a.numerology.num_subcarriers, a.num_rx, a.num_tx);
  }
  a.time_s.insert(a.time_s.end(), b.time_s.begin(), b.time_s.end());
  a.csi.insert(a.csi.end(), b.csi.begin(), b.csi.end());
  a.report.merge(b.report);
}

}  // namespace csipos::capture
