// SPDX-License-Identifier: MIT
// Allocating a chunk of rows (io/dataset.h). Apart from the reader and writer, so code that only
// shapes rows (the simulator's, the Python module's) links no HDF5.
#include "csipos/io/dataset.h"

namespace csipos::io {

dataset_chunk make_chunk(const dataset_header& h, std::size_t n) {
  dataset_chunk c;
  c.num_samples = n;
  c.positions.assign(n * static_cast<std::size_t>(h.num_dims), 0.0);
  if (h.has_time) c.time_s.assign(n, 0.0);
  for (std::size_t b = 0; b < h.aps.size(); ++b) {
    c.csi.emplace_back(n * static_cast<std::size_t>(h.numerology.num_subcarriers) * static_cast<std::size_t>(h.aps[b].num_rx) *
                         static_cast<std::size_t>(h.aps[b].num_tx));
    if (h.has_valid) c.valid.emplace_back(n, std::uint8_t{1});
  }
  return c;
}

}  // namespace csipos::io
