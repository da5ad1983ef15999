// SPDX-License-Identifier: MIT
// A capture and its positions written as a dataset file (io/csi_capture.h). Apart from the
// importers, so code that only decodes captures (the Python module's) links no HDF5.
#include "csipos/capture/csi_capture.h"

#include "csipos/core/check.h"
#include "csipos/core/error.h"
#include "csipos/io/dataset.h"

#include <fmt/format.h>

#include <algorithm>

namespace csipos::capture {

void write_capture_dataset(const std::filesystem::path& path, const csi_capture& capture,
                           const std::vector<double>& positions, int num_dims, const std::string& ap_name,
                           const std::string& created_by) {
  const std::size_t n = capture.num_rows(), d = static_cast<std::size_t>(num_dims);
  CSIPOS_CHECK(positions.size() == n * d && capture.csi.size() == n * capture.row_size());
  if (n == 0) raise("cannot write '{}': no rows to write (every packet was dropped)", path.string());
  io::dataset_header h;
  h.numerology = capture.numerology;
  h.num_dims = num_dims;
  h.aps.push_back({.name = ap_name, .num_rx = capture.num_rx, .num_tx = capture.num_tx, .position_m = std::nullopt});
  h.created_by = created_by;
  h.has_time = true;
  io::dataset_writer w(path, h);
  constexpr std::size_t block = 1024;
  for (std::size_t first = 0; first < n; first += block) {
    const std::size_t m = std::min(block, n - first);
    auto chunk = io::make_chunk(h, m);
    std::copy_n(positions.begin() + static_cast<std::ptrdiff_t>(first * d), m * d, chunk.positions.begin());
    std::copy_n(capture.time_s.begin() + static_cast<std::ptrdiff_t>(first), m, chunk.time_s.begin());
    std::copy_n(capture.csi.begin() + static_cast<std::ptrdiff_t>(first * capture.row_size()), m * capture.row_size(),
                chunk.csi[0].begin());
    w.append(chunk);
  }
  w.commit();
}

}  // namespace csipos::capture
