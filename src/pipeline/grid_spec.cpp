// SPDX-License-Identifier: MIT
#include "csipos/pipeline/grid_spec.h"

#include "csipos/core/error.h"
#include "csipos/io/point_file.h"

namespace csipos::pipeline {

grid::grid make_grid(const grid_spec& spec, const io::dataset_header& header, std::span<const double> positions_m) {
  if (!spec.file.empty()) {
    auto points = io::read_point_file(spec.file);
    if (points.num_dims != header.num_dims) {
      raise("grid file '{}' is {}-D but the positions are {}-D", spec.file, points.num_dims, header.num_dims);
    }
    return grid::make_irregular_grid(std::move(points.points), points.num_dims);
  }
  if (static_cast<int>(spec.counts.size()) != header.num_dims) {
    raise("grid counts: {} given, {}-D positions need {}", spec.counts.size(), header.num_dims, header.num_dims);
  }
  if (!header.area_min_m.empty() && spec.margin_m == 0.0) {
    return grid::make_regular_grid(header.area_min_m, header.area_max_m, spec.counts);
  }
  return grid::regular_grid_over(positions_m, header.num_dims, spec.counts, spec.margin_m);
}

}  // namespace csipos::pipeline
