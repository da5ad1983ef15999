// SPDX-License-Identifier: MIT
#include "csipos/pipeline/grid_spec.h"

#include "csipos/core/error.h"
#include "csipos/io/point_file.h"

namespace csipos::pipeline {

std::vector<int> counts_per_axis(const grid_spec& spec, int num_dims) {
  if (spec.counts.size() == 1) return std::vector<int>(static_cast<std::size_t>(num_dims), spec.counts[0]);
  if (static_cast<int>(spec.counts.size()) != num_dims) {
    raise("grid counts: {} given, {}-D positions need {} (or one for every axis)", spec.counts.size(), num_dims,
          num_dims);
  }
  return spec.counts;
}

grid::grid make_grid(const grid_spec& spec, const io::dataset_header& header, std::span<const double> positions_m) {
  if (!spec.file.empty()) {
    auto points = io::read_point_file(spec.file);
    if (points.num_dims != header.num_dims) {
      raise("grid file '{}' is {}-D but the positions are {}-D", spec.file, points.num_dims, header.num_dims);
    }
    try {
      return grid::make_irregular_grid(std::move(points.points), points.num_dims);
    } catch (const error& e) {
      raise("grid file '{}': {}", spec.file, e.what());
    }
  }
  const auto counts = counts_per_axis(spec, header.num_dims);
  if (!header.area_min_m.empty() && spec.margin_m == 0.0) {
    return grid::make_regular_grid(header.area_min_m, header.area_max_m, counts);
  }
  return grid::regular_grid_over(positions_m, header.num_dims, counts, spec.margin_m);
}

}  // namespace csipos::pipeline
