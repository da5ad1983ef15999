// SPDX-License-Identifier: MIT
// Lists of points from files: irregular grids (a fingerprint survey's reference points).
//   CSV:  one point per line, `x,y` or `x,y,z` in metres; an optional header line
//         (any line whose first field is not a number), blank lines and `#` comments skipped.
//         A header that names `x`, `y` (and `z`) among other columns selects them, so a
//         survey's coordinates file (`file,x,y`) is its grid.
//   HDF5: dataset /grid_points float [K, D].
#pragma once

#include <filesystem>
#include <vector>

namespace csipos::io {

struct point_list {
  int num_dims = 2;
  /// [K, D] row-major.
  std::vector<double> points;
};

/// Reads by extension: .csv, or .h5 / .hdf5. Throws csipos::error with file and line.
point_list read_point_file(const std::filesystem::path& path);

}  // namespace csipos::io
