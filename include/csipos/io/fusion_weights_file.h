// SPDX-License-Identifier: MIT
// NN fusion's trained layer (section IV-C), as `csipos fuse --method nn --save-weights` writes it
// and `csipos fusion-service --method nn --nn-weights` reads it (docs/fusion.md):
//   /weights              float64 [D, B' K]  G_bar: x_hat = G_bar [p[1]; ...; p[B']]
//   /grid_points          float64 [K, D]     the grid of every map [m]
//   /residual_covariance  float64 [D, D]     E[e e^T] of the layer's errors on its held-out rows [m^2]
//   /slot/<b>             group, b = 0..B'-1: which map p[b] is - attributes ap (the AP's name
//                         in the dataset, as the agents name their AP) and tx (its TX antenna,
//                         -1: a network of every TX antenna; core/receiver_id.h)
// Root attributes: format = "csipos-fusion-weights", version = 1, source (the training dataset
// the layer was fitted on), source_fingerprint, fingerprint_version, num_fit_rows, best_epoch, and the held-out MDE
// of averaging and of the kept weights [m] (averaging_mde_m, validation_mde_m), and xxh3_64
// (XXH3-64 over every attribute and array; checked on read, absent in files written before it).
#pragma once

#include "csipos/core/receiver_id.h"
#include "csipos/io/fingerprint.h"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace csipos::io {

struct fusion_weights_file {
  int num_dims = 2;
  std::vector<receiver_id> slots;             // [B'] the map p[b] is of receiver slots[b]; distinct
  std::vector<double> grid_points;            // [K, D]
  std::vector<double> weights;                // [D, B' K]
  std::vector<double> residual_covariance;    // [D, D]
  std::string source, source_fingerprint;
  /// The version of source_fingerprint (io::dataset_fingerprint; 1 in files written before it).
  int fingerprint_version = io::fingerprint_version;
  std::size_t num_fit_rows = 0;
  int best_epoch = 0;
  double averaging_mde_m = 0.0, validation_mde_m = 0.0;

  std::size_t num_grid_points() const { return grid_points.size() / static_cast<std::size_t>(num_dims); }
};

/// Writes atomically (temporary file, then rename); throws csipos::error when the shapes disagree.
void write_fusion_weights_file(const std::filesystem::path& path, const fusion_weights_file& w);
/// Reads and validates (shapes, distinct slots, finite values, a symmetric positive
/// semi-definite residual covariance); throws csipos::error naming the file and the problem.
fusion_weights_file read_fusion_weights_file(const std::filesystem::path& path);

}  // namespace csipos::io
