// SPDX-License-Identifier: MIT
// Small datasets for the io tests.
#pragma once

#include "csipos/core/rng.h"
#include "csipos/io/dataset.h"

#include <filesystem>
#include <string>

namespace csipos::io::testing_support {

/// A fresh empty directory under the system temp dir, removed by the destructor.
class temp_dir {
 public:
  explicit temp_dir(const std::string& tag);
  ~temp_dir();
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

/// Two APs (4x2 and 3x1), VHT20 (W = 64), 2-D positions, time and valid flags.
dataset_header small_header();

/// n rows of random CSI (untrained tones included, to check the writer zeroes them).
dataset_chunk random_chunk(const dataset_header& header, std::size_t n, std::uint64_t seed);

/// Writes `num_chunks` random chunks of `rows_per_chunk` rows and returns them concatenated.
dataset_chunk write_random_dataset(const std::filesystem::path& path, const dataset_header& header,
                                   std::size_t num_chunks, std::size_t rows_per_chunk);

}  // namespace csipos::io::testing_support
