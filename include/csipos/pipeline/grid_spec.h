// SPDX-License-Identifier: MIT
// Where a model's grid comes from: a regular lattice over the dataset's target area (or the
// training positions' bounding box), or an irregular grid file.
#pragma once

#include "csipos/grid/grid.h"
#include "csipos/io/dataset.h"

#include <span>
#include <string>
#include <type_traits>
#include <vector>

namespace csipos::pipeline {

struct grid_spec {
  /// Points per axis of a regular grid over the dataset's target area (its area attributes,
  /// else the training positions' bounding box grown by margin_m), each >= 2: one per axis, or
  /// one count for every axis. 22 x 22 is the paper's.
  std::vector<int> counts{22};
  /// Growth of the training positions' box on every side [m], >= 0.
  double margin_m = 0.0;
  /// An irregular grid file (CSV or HDF5, see io/point_file.h) instead, when not empty.
  std::string file;

  bool operator==(const grid_spec&) const = default;
};

/// The field list of grid_spec (core/fields.h).
template <typename Visitor, typename Config>
  requires std::is_same_v<std::remove_const_t<Config>, grid_spec>
void visit_fields(Visitor& v, Config& c) {
  v.field("counts", c.counts,
          {.flag = "--grid", .help = "regular grid points per axis (one value: the same on every axis)", .min = 2,
           .min_count = 1, .max_count = 3});
  v.field("margin_m", c.margin_m, {.flag = "--grid-margin", .help = "grow the training positions' box by this [m]", .min = 0});
  v.field("file", c.file, {.flag = "--grid-file", .help = "irregular grid points (CSV x,y[,z] or HDF5 /grid_points)"});
}

/// The counts per axis for `num_dims`-D positions: one count repeated on every axis, or the
/// counts as given; throws csipos::error when neither fits.
std::vector<int> counts_per_axis(const grid_spec& spec, int num_dims);

/// The grid of `spec` for a dataset with `header` whose training positions are `positions_m`
/// [N, D]. Throws csipos::error when the counts or the grid file do not match the positions'
/// dimension.
grid::grid make_grid(const grid_spec& spec, const io::dataset_header& header, std::span<const double> positions_m);

}  // namespace csipos::pipeline
