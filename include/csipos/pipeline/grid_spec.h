// SPDX-License-Identifier: MIT
// Where a model's grid comes from: a regular lattice over the dataset's target area (or the
// training positions' bounding box), or an irregular grid file.
#pragma once

#include "csipos/grid/grid.h"
#include "csipos/io/dataset.h"

#include <span>
#include <string>
#include <vector>

namespace csipos::pipeline {

struct grid_spec {
  /// Points per axis of a regular grid over the dataset's target area (its area attributes,
  /// else the training positions' bounding box grown by margin_m). {22, 22} is the paper's.
  std::vector<int> counts{22, 22};
  double margin_m = 0.0;
  /// An irregular grid file (CSV or HDF5, see io/point_file.h) instead, when not empty.
  std::string file;
};

/// The grid of `spec` for a dataset with `header` whose training positions are `positions_m`
/// [N, D]. Throws csipos::error when the counts or the grid file do not match the positions'
/// dimension.
grid::grid make_grid(const grid_spec& spec, const io::dataset_header& header, std::span<const double> positions_m);

}  // namespace csipos::pipeline
