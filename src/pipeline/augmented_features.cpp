// SPDX-License-Identifier: MIT
#include "csipos/pipeline/augmented_features.h"

#include "csipos/core/check.h"

#include <algorithm>

namespace csipos::pipeline {

augmented_features::augmented_features(const io::dataset_reader& reader, const feature_selection& selection,
                                       const augmentation_config& config, std::uint64_t seed, int threads,
                                       std::span<const std::int64_t> source_rows, std::span<const float> clean)
    : header_(reader.header()),
      config_(config),
      seed_(seed),
      threads_(threads),
      extractor_(header_, reader.path().string(), selection, threads),
      clean_(clean),
      num_features_(extractor_.num_features()) {
  validate(config_);
  CSIPOS_CHECK(clean_.size() == source_rows.size() * num_features_);
  const auto& aps = extractor_.aps();
  csi_.resize(aps.size());
  for (std::size_t k = 0; k < aps.size(); ++k) csi_[k].reserve(source_rows.size() * csi_row_size(aps[k]));
  // Rows in increasing source order, read chunk by chunk.
  io::dataset_chunk chunk;
  for (std::size_t first = 0, next = 0; first < reader.num_samples() && next < source_rows.size(); first += chunk_rows) {
    reader.read_into(first, chunk_rows, chunk);
    while (next < source_rows.size() && static_cast<std::size_t>(source_rows[next]) < first + chunk.num_samples) {
      const auto i = static_cast<std::size_t>(source_rows[next]) - first;
      for (std::size_t k = 0; k < aps.size(); ++k) {
        const std::size_t row = csi_row_size(aps[k]);
        csi_[k].insert(csi_[k].end(), chunk.csi[aps[k]].begin() + static_cast<std::ptrdiff_t>(i * row),
                       chunk.csi[aps[k]].begin() + static_cast<std::ptrdiff_t>((i + 1) * row));
      }
      ++next;
    }
  }
  // extract_features hands the rows in increasing order; anything else would misplace them.
  for (std::size_t k = 0; k < aps.size(); ++k) CSIPOS_CHECK(csi_[k].size() == source_rows.size() * csi_row_size(aps[k]));
}

std::size_t augmented_features::csi_row_size(std::size_t ap) const {
  const auto& a = header_.aps[ap];
  return static_cast<std::size_t>(header_.numerology.num_subcarriers) * static_cast<std::size_t>(a.num_rx * a.num_tx);
}

void augmented_features::features(int epoch, std::span<const std::int64_t> rows, std::span<float> out) const {
  CSIPOS_CHECK(out.size() == rows.size() * num_features_);
  const auto& aps = extractor_.aps();
  chunk_feature_extractor::rows extracted;
  auto chunk = io::make_chunk(header_, std::min(chunk_rows, rows.size()));
  for (std::size_t first = 0; first < rows.size(); first += chunk_rows) {
    const std::size_t m = std::min(chunk_rows, rows.size() - first);
    if (m != chunk.num_samples) chunk = io::make_chunk(header_, m);
#pragma omp parallel for num_threads(threads_) schedule(static)
    for (std::size_t i = 0; i < m; ++i) {
      const auto r = static_cast<std::size_t>(rows[first + i]);
      rng engine(derive_seed(derive_seed(seed_, 1000 + static_cast<std::uint64_t>(epoch)), r));
      for (std::size_t k = 0; k < aps.size(); ++k) {
        const auto& ap = header_.aps[aps[k]];
        const std::size_t row = csi_row_size(aps[k]);
        const std::span<cf32> dst(chunk.csi[aps[k]].data() + i * row, row);
        std::copy_n(csi_[k].begin() + static_cast<std::ptrdiff_t>(r * row), row, dst.begin());
        augment_row(dst, header_.numerology, ap.num_rx, ap.num_tx, config_, engine);
      }
    }
    extractor_.extract(chunk, extracted);
    for (std::size_t i = 0; i < m; ++i) {
      // A row the augmentation made unusable (it cannot, short of zero CSI) keeps its features.
      const float* src = extracted.keep[i] ? extracted.values.data() + i * num_features_
                                           : clean_.data() + static_cast<std::size_t>(rows[first + i]) * num_features_;
      std::copy_n(src, num_features_, out.data() + (first + i) * num_features_);
    }
  }
}

}  // namespace csipos::pipeline
