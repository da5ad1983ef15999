// SPDX-License-Identifier: MIT
#include "csipos/features/extractor.h"

#include "csipos/core/check.h"
#include "csipos/core/parallel.h"
#include "csipos/dsp/dft.h"
#include "csipos/dsp/gemm.h"
#include "csipos/features/autocorrelation.h"
#include "csipos/features/beamspace.h"
#include "csipos/features/feature_vector.h"

#include <algorithm>
#include <atomic>
#include <cmath>

namespace csipos::features {

feature_extractor::feature_extractor(const feature_config& config,
                                     const ofdm_numerology& numerology, int num_rx, int num_tx,
                                     int num_threads)
    : config_(config),
      numerology_(numerology),
      num_rx_(num_rx),
      num_tx_(num_tx),
      num_taps_(resolved_num_taps(config, numerology)),
      num_threads_(std::max(1, num_threads)) {
  validate(config_, numerology_, num_rx, num_tx);
  features_per_tx_ = features::features_per_tx(config_, numerology_, num_rx);
  num_features_ = features_per_tx_ * static_cast<std::size_t>(num_tx);
  dft_ = dsp::make_dft_fftw();
  if (config_.type == feature_type::autocorr) {
    autocorrelation_ = std::make_unique<autocorrelation_fft>(num_tx, num_rx, num_taps_);
  }
  if (config_.type != feature_type::autocorr_freq) {
    transform_ = std::make_unique<delay_transform>(numerology_, num_taps_, config_.first_tap,
                                                   config_.delay);
  }
}

feature_extractor::~feature_extractor() = default;

// One worker thread's buffers. They live as long as the thread (thread_local in extract()): a
// stream's worker calls extract() once per chunk, and allocating and zero-filling them on every
// call would be done again for every 128 rows. Every buffer is written before it is read.
struct feature_extractor::scratch {
  std::vector<cf32> taps, transform_work, padded, r, lags_work;
};

std::size_t feature_extractor::extract(std::span<const cf32> csi, std::size_t num_samples,
                                       std::span<float> features,
                                       std::span<std::uint8_t> valid) const {
  const std::size_t row = static_cast<std::size_t>(numerology_.num_subcarriers * num_rx_ * num_tx_);
  CSIPOS_CHECK_EQ(csi.size(), num_samples * row);
  CSIPOS_CHECK_EQ(features.size(), num_samples * num_features_);
  CSIPOS_CHECK_EQ(valid.size(), num_samples);
  // Workers take whole blocks of block_samples rows (aligned to the first row) from a shared
  // counter, so each row is computed in the same block shape whichever worker takes it: results
  // are bit-identical for 1 or N threads.
  const std::size_t num_blocks = (num_samples + block_samples - 1) / block_samples;
  const std::size_t workers = std::min<std::size_t>(static_cast<std::size_t>(num_threads_), num_blocks);
  const std::size_t w = static_cast<std::size_t>(numerology_.num_subcarriers);
  const std::size_t mr = static_cast<std::size_t>(num_rx_), mt = static_cast<std::size_t>(num_tx_);
  const std::size_t c = static_cast<std::size_t>(num_taps_);
  const std::size_t lags = (2 * mr) * (2 * c);
  std::atomic<std::size_t> next_block{0};
  parallel_for(workers, num_threads_, [&](std::size_t) {
    // One BLAS thread per worker: our threads already share the cores, and OpenBLAS's OpenMP
    // partitioning must not change the rounding (dsp/gemm.h: the setting is the calling thread's).
    const dsp::blas_thread_scope one_blas_thread(1);
    thread_local scratch s;
    s.taps.resize(block_samples * mt * mr * c);
    s.r.resize(mt * lags);
    s.lags_work.resize(std::max({lags, autocorrelation_frequency_work_size(num_rx_, w), autocorrelation_ ? autocorrelation_->work_size() : 0}));
    for (std::size_t b = next_block++; b < num_blocks; b = next_block++) {
      const std::size_t first = b * block_samples;
      extract_block(csi, first, std::min(block_samples, num_samples - first), features, valid, s);
    }
  });
  return static_cast<std::size_t>(std::count(valid.begin(), valid.end(), std::uint8_t{1}));
}

void feature_extractor::extract_block(std::span<const cf32> csi, std::size_t b0, std::size_t n,
                                      std::span<float> features, std::span<std::uint8_t> valid,
                                      scratch& s) const {
  const std::size_t w = static_cast<std::size_t>(numerology_.num_subcarriers);
  const std::size_t mr = static_cast<std::size_t>(num_rx_), mt = static_cast<std::size_t>(num_tx_);
  const std::size_t c = static_cast<std::size_t>(num_taps_);
  const std::size_t row = w * mr * mt;
  const std::size_t lags = (2 * mr) * (2 * c);
  std::span<const cf32> block_csi = csi.subspan(b0 * row, n * row);
  if (transform_) {
    // The delay transform always sees a full block (a short last block is zero-padded): the
    // BLAS kernel, and so the rounding, is then the same for every row.
    if (n < block_samples) {
      s.padded.assign(block_samples * row, cf32(0.0f));
      std::copy(block_csi.begin(), block_csi.end(), s.padded.begin());
      block_csi = s.padded;
    }
    transform_->apply(block_csi, block_samples, num_rx_, num_tx_, s.taps, s.transform_work);
  }
  // Lag features go straight into the vector's [Re; Im] layout: over (m, kappa, tau) for the
  // AP's vector, Eq. (CSIfeatures), or per TX block with per_tx. Compact ones stack the complex
  // lags below.
  const bool split = config_.type != feature_type::beamspace && !config_.compact;
  const std::size_t stride = config_.per_tx ? 2 * lags : lags;  // from TX m's lags to m + 1's
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t sample = b0 + i;
    const auto out = features.subspan(sample * num_features_, num_features_);
    // Every TX antenna's lag array at once (one batch of transforms), then per TX antenna: the lags
    // (autocorr types) or magnitudes (beamspace).
    const std::span<const cf32> taps_i = std::span<const cf32>(s.taps).subspan(i * mt * mr * c, mt * mr * c);
    const std::span<float> re = split ? out : std::span<float>();
    const std::span<float> im = split ? out.subspan(config_.per_tx ? lags : mt * lags) : std::span<float>();
    if (autocorrelation_ && split) {
      (*autocorrelation_)(taps_i, *dft_, autocorrelation_fft::split_lags{re, im, stride}, s.lags_work);
    } else if (autocorrelation_) {
      (*autocorrelation_)(taps_i, *dft_, s.r, s.lags_work);
    }
    for (std::size_t m = 0; m < mt; ++m) {
      const auto f_m = out.subspan(m * features_per_tx_, features_per_tx_);
      const std::span<cf32> r_m(s.r.data() + m * lags, lags);
      switch (config_.type) {
        case feature_type::autocorr:
          break;  // computed above
        case feature_type::autocorr_freq:
          if (split) {
            autocorrelation_frequency(block_csi.subspan(i * row, row), numerology_, num_rx_, num_tx_,
                                      static_cast<int>(m), num_taps_, *dft_, re.subspan(m * stride, lags),
                                      im.subspan(m * stride, lags), s.lags_work);
          } else {
            autocorrelation_frequency(block_csi.subspan(i * row, row), numerology_, num_rx_, num_tx_,
                                      static_cast<int>(m), num_taps_, *dft_, r_m, s.lags_work);
          }
          break;
        case feature_type::beamspace:
          beamspace_magnitude(std::span<const cf32>(s.taps).subspan((i * mt + m) * mr * c, mr * c),
                              num_rx_, num_taps_, f_m);
          break;
      }
      if (config_.type != feature_type::beamspace && !split) {
        stack_compact(r_m, 1, static_cast<int>(2 * mr), static_cast<int>(2 * c), f_m);
      }
    }
    // Eq. (CSIfeatures) normalisation, over the AP's vector or each TX block alone.
    bool ok = true;
    if (config_.per_tx) {
      for (std::size_t m = 0; m < mt; ++m) ok &= normalise(out.subspan(m * features_per_tx_, features_per_tx_));
    } else {
      ok = normalise(out);
    }
    valid[sample] = ok ? 1 : 0;
    if (!ok) std::fill(out.begin(), out.end(), 0.0f);
  }
}

}  // namespace csipos::features
