// SPDX-License-Identifier: MIT
// Batch feature extraction over dataset rows: multi-threaded, one chunk at a time.
#pragma once

#include "csipos/features/autocorrelation.h"
#include "csipos/features/delay_transform.h"
#include "csipos/features/feature_config.h"

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

namespace csipos::features {

/// Extracts features of one AP's CSI.
class feature_extractor {
 public:
  /// For a link with num_rx x num_tx antennas on `numerology`; validates the configuration.
  /// `num_threads` worker threads (>= 1) share each batch, block by block (a worker that is
  /// slowed, e.g. by another thread on its core, takes fewer blocks).
  feature_extractor(const feature_config& config, const ofdm_numerology& numerology, int num_rx,
                    int num_tx, int num_threads = 1);
  ~feature_extractor();

  const feature_config& config() const { return config_; }
  /// Reals per sample: MT * F_m (per-TX vectors are consecutive, each normalised alone).
  std::size_t num_features() const { return num_features_; }
  std::size_t features_per_tx() const { return features_per_tx_; }
  int num_rx() const { return num_rx_; }
  int num_tx() const { return num_tx_; }

  /// csi [n, W, MR, MT] -> features [n, num_features()]. valid[i] = 0 where sample i is all
  /// zero or not finite (its features are then 0 and must be skipped). Returns the number of
  /// valid samples.
  std::size_t extract(std::span<const cf32> csi, std::size_t num_samples,
                      std::span<float> features, std::span<std::uint8_t> valid) const;

 private:
  struct scratch;
  /// Rows [first, first + count) of one block, with one worker's scratch buffers.
  void extract_block(std::span<const cf32> csi, std::size_t first, std::size_t count,
                     std::span<float> features, std::span<std::uint8_t> valid, scratch& s) const;

  /// Rows per delay-transform call (one cgemm of 32 x MR x MT rows).
  static constexpr std::size_t block_samples = 32;

  feature_config config_;
  ofdm_numerology numerology_;
  int num_rx_, num_tx_, num_taps_, num_threads_;
  std::size_t features_per_tx_, num_features_;
  std::unique_ptr<dsp::dft> dft_;
  std::unique_ptr<delay_transform> transform_;
  std::unique_ptr<autocorrelation_fft> autocorrelation_;  // autocorr type only
};

}  // namespace csipos::features
