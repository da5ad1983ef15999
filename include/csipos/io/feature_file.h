// SPDX-License-Identifier: MIT
// The features file written by `csipos features` (docs/features.md):
//   /features    float32 [N, F]  (or [N, MT, F_m] for per-TX vectors of one AP)
//   /positions   float64 [N, D]
//   /source_row  int64   [N]     row of the dataset each feature row came from
// with the feature configuration as root attributes, and xxh3_64 (XXH3-64 over them and the
// arrays; checked on read, absent in files written before it). Written streaming and atomically.
#pragma once

#include "csipos/io/fingerprint.h"

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace csipos::io {

/// Root attributes of a features file.
struct feature_file_header {
  /// "autocorr", "autocorr-freq" or "beamspace"; "ls" or "ifft".
  std::string type, delay;
  /// Delay taps C and the first tap of the window.
  int cp_length = 0, first_tap = 0;
  int num_rx = 0, num_tx = 0;
  /// AP index, or -1 for features stacked over all APs.
  int ap = 0;
  bool per_tx = false, compact = false;
  int num_dims = 2;
  /// Shape of one row of /features: {F} or {MT, F_m}.
  std::vector<std::size_t> row_shape;
  /// The dataset the features came from, and its io::dataset_fingerprint (attribute
  /// source_fingerprint; empty in files written before it existed) in version
  /// fingerprint_version (attribute fingerprint_version; 1 in files written before it).
  std::string source{}, source_fingerprint{};
  int fingerprint_version = io::fingerprint_version;
};

class feature_writer {
 public:
  feature_writer(std::filesystem::path path, const feature_file_header& header);
  ~feature_writer();
  feature_writer(const feature_writer&) = delete;
  feature_writer& operator=(const feature_writer&) = delete;

  /// Appends n rows: features [n, prod(row_shape)], positions [n, D], source rows [n].
  void append(std::size_t n, std::span<const float> features, std::span<const double> positions,
              std::span<const std::int64_t> source_rows);
  std::size_t num_rows() const;
  /// Records the number of dataset rows that were dropped, then closes and renames into place.
  void commit(std::size_t num_dropped);

 private:
  struct impl;
  std::unique_ptr<impl> impl_;
};

/// Everything in a features file, read at once.
struct feature_file {
  feature_file_header header;
  std::size_t num_rows = 0;
  std::vector<float> features;
  std::vector<double> positions;
  std::vector<std::int64_t> source_rows;
  std::size_t num_dropped = 0;
};

/// Reads a features file; throws csipos::error naming the file and the problem.
feature_file read_feature_file(const std::filesystem::path& path);

}  // namespace csipos::io
