// SPDX-License-Identifier: MIT
// The training rows' features under a fresh augmentation draw per epoch (augmentation.h): their
// CSI kept in memory once, a new draw of gain, noise and delay applied before every epoch, the
// features extracted again. Row r of epoch e always gets the same draw, derive_seed(seed, e, r),
// whatever the thread count.
#pragma once

#include "csipos/pipeline/augmentation.h"
#include "csipos/pipeline/feature_stream.h"

#include <cstdint>
#include <span>
#include <vector>

namespace csipos::pipeline {

class augmented_features {
 public:
  /// Keeps the CSI of `source_rows` (increasing dataset rows, the rows of extract_features) of
  /// `reader`; `clean` [rows, num_features] are their measured features, used for a row the
  /// augmentation made unusable. `reader` may close afterwards; `clean` must outlive this.
  augmented_features(const io::dataset_reader& reader, const feature_selection& selection,
                     const augmentation_config& config, std::uint64_t seed, int threads,
                     std::span<const std::int64_t> source_rows, std::span<const float> clean);
  augmented_features(const augmented_features&) = delete;  // the extractor points at header_
  augmented_features& operator=(const augmented_features&) = delete;

  /// Features of the rows `rows` (indices into source_rows) under epoch `epoch`'s draw, into
  /// `out` [rows.size(), num_features].
  void features(int epoch, std::span<const std::int64_t> rows, std::span<float> out) const;

 private:
  std::size_t csi_row_size(std::size_t ap) const;

  io::dataset_header header_;
  augmentation_config config_;
  std::uint64_t seed_;
  int threads_;
  chunk_feature_extractor extractor_;
  std::span<const float> clean_;
  std::size_t num_features_;
  std::vector<std::vector<cf32>> csi_;  // per chosen AP: [n, W, MR, MT]
};

}  // namespace csipos::pipeline
