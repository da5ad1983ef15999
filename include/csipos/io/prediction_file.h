// SPDX-License-Identifier: MIT
// The predictions file written by `csipos predict` and `csipos fuse` (docs/training.md):
//   /positions_est  float64 [N, D]   estimated positions [m]
//   /variance       float64 [N, D]   per-axis variance of the estimate [m^2]: the probability
//                                    map's, times variance_scale (probmap only)
//   /probmaps       float32 [N, K]   probability maps (probmap models only)
//   /grid_points    float64 [K, D]   the grid of the maps (probmap only)
//   /source_row     int64   [N]      the test dataset row of each prediction
// Root attributes: format = "csipos-predictions", version = 1, method, model, source, and
// source_fingerprint (dataset_fingerprint of the source; files written before it have none) and
// fingerprint_version (its version; files written before it have version 1);
// for a network of one AP, ap (the dataset's AP name) and tx (its TX antenna, -1: all of them);
// variance_scale (the covariance calibration applied to /variance, model/model.h; absent: 1);
// xxh3_64 (XXH3-64 over every attribute and array, 16 hex digits; checked on read, absent in
// files written before it).
#pragma once

#include "csipos/core/receiver_id.h"
#include "csipos/io/fingerprint.h"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace csipos::io {

struct prediction_file {
  std::string method, model, source;
  /// io::dataset_fingerprint of the dataset the rows come from, in version fingerprint_version
  /// (attribute fingerprint_version; 1 in files written before it); empty when unknown.
  std::string source_fingerprint;
  int fingerprint_version = io::fingerprint_version;
  /// The receiver of a network of one AP (attributes ap and tx, -1 for every TX antenna);
  /// nullopt for a network of every AP, a fused file, or a file that predates it. NN fusion's
  /// weights name their maps by it (io/fusion_weights_file.h).
  std::optional<receiver_id> receiver;
  int num_dims = 2;
  std::size_t num_rows = 0, num_grid_points = 0, num_dropped = 0;
  std::vector<double> positions_est, variance;  // [N, D]; variance empty for coordinate models
  /// The calibration in /variance: each map's own variance times this (eval/variance_calibration.h);
  /// 1 for raw or uncalibrated maps and for fused files. gauss-full scales the covariance it
  /// computes from a map by it.
  double variance_scale = 1.0;
  /// The rows are those the model held back from training (csipos predict --held-back;
  /// attribute held_back = 1): what a fusion rule may be calibrated on.
  bool held_back = false;
  std::vector<float> probmaps;                  // [N, K] or empty
  std::vector<double> grid_points;              // [K, D] or empty
  std::vector<std::int64_t> source_rows;        // [N]
};

/// Writes atomically (temporary file, then rename).
void write_prediction_file(const std::filesystem::path& path, const prediction_file& p);
/// Reads and validates shapes and the checksum; throws csipos::error naming the file and the problem.
prediction_file read_prediction_file(const std::filesystem::path& path);

}  // namespace csipos::io
