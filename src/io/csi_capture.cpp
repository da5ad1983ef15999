// SPDX-License-Identifier: MIT
#include "csipos/io/csi_capture.h"

#include "csipos/core/check.h"
#include "csipos/core/error.h"
#include "csipos/io/dataset.h"

#include <fmt/format.h>

#include <algorithm>
#include <fstream>

namespace csipos::io {

std::vector<std::uint8_t> read_file_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) raise("cannot read '{}': no such file or not readable", path.string());
  in.seekg(0, std::ios::end);
  const auto size = static_cast<std::streamoff>(in.tellg());
  if (size < 0) raise("cannot read '{}': not a regular file", path.string());
  in.seekg(0);
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
  if (size > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), size)) raise("cannot read '{}': read failed", path.string());
  return bytes;
}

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

void write_capture_dataset(const std::filesystem::path& path, const csi_capture& capture,
                           const std::vector<double>& positions, int num_dims, const std::string& ap_name,
                           const std::string& created_by) {
  const std::size_t n = capture.num_rows(), d = static_cast<std::size_t>(num_dims);
  CSIPOS_CHECK(positions.size() == n * d && capture.csi.size() == n * capture.row_size());
  if (n == 0) raise("cannot write '{}': no rows to write (every packet was dropped)", path.string());
  dataset_header h;
  h.numerology = capture.numerology;
  h.num_dims = num_dims;
  h.aps.push_back({.name = ap_name, .num_rx = capture.num_rx, .num_tx = capture.num_tx, .position_m = std::nullopt});
  h.created_by = created_by;
  h.has_time = true;
  dataset_writer w(path, h);
  constexpr std::size_t block = 1024;
  for (std::size_t first = 0; first < n; first += block) {
    const std::size_t m = std::min(block, n - first);
    auto chunk = make_chunk(h, m);
    std::copy_n(positions.begin() + static_cast<std::ptrdiff_t>(first * d), m * d, chunk.positions.begin());
    std::copy_n(capture.time_s.begin() + static_cast<std::ptrdiff_t>(first), m, chunk.time_s.begin());
    std::copy_n(capture.csi.begin() + static_cast<std::ptrdiff_t>(first * capture.row_size()), m * capture.row_size(),
                chunk.csi[0].begin());
    w.append(chunk);
  }
  w.commit();
}

}  // namespace csipos::io
