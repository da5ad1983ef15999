// SPDX-License-Identifier: MIT
#include "csipos/features/delay_transform.h"

#include "csipos/core/check.h"
#include "csipos/core/units.h"
#include "csipos/dsp/partial_dft_inverse.h"
#include "csipos/dsp/gemm.h"

#include <cmath>

namespace csipos::features {

delay_transform::delay_transform(const ofdm_numerology& numerology, int num_taps, int first_tap,
                                 delay_method method)
    : numerology_(numerology), num_taps_(num_taps), first_tap_(first_tap), method_(method) {
  validate(numerology_);
  CSIPOS_CHECK(num_taps >= 1 && num_taps <= static_cast<int>(numerology.used_subcarriers.size()));
  const int w = numerology.num_subcarriers;
  if (method == delay_method::ls) {
    // pinv(D), D[j, k] = exp(-j 2 pi s_j (first_tap + k) / W) over the trained tones, in double.
    std::vector<long> tones;
    for (int index : numerology.used_subcarriers) tones.push_back(subcarrier_number(index, w));
    const auto p = dsp::partial_dft_pseudo_inverse(tones, w, first_tap, num_taps);
    pinv_.resize(p.data.size());
    for (std::size_t i = 0; i < p.data.size(); ++i) pinv_[i] = cf32(p.data[i]);
  } else {
    dft_ = dsp::make_dft_fftw();
  }
}

void delay_transform::apply(std::span<const cf32> csi, std::size_t num_samples, int num_rx,
                            int num_tx, std::span<cf32> taps, std::vector<cf32>& work) const {
  const std::size_t w = static_cast<std::size_t>(numerology_.num_subcarriers);
  const std::size_t pairs = static_cast<std::size_t>(num_rx) * num_tx;
  const std::size_t c = static_cast<std::size_t>(num_taps_);
  CSIPOS_CHECK_EQ(csi.size(), num_samples * w * pairs);
  CSIPOS_CHECK_EQ(taps.size(), num_samples * pairs * c);
  const auto& used = numerology_.used_subcarriers;
  const std::size_t rows = num_samples * pairs;

  // Scatters row (sample b, pair p = rx * MT + tx) of the per-pair taps into [b, tx, rx, k].
  auto scatter = [&](std::span<const cf32> per_pair, std::size_t row_stride, auto&& tap_value) {
    for (std::size_t b = 0; b < num_samples; ++b) {
      for (std::size_t p = 0; p < pairs; ++p) {
        const std::size_t rx = p / num_tx, tx = p % num_tx;
        const cf32* row = per_pair.data() + (b * pairs + p) * row_stride;
        cf32* out = taps.data() + ((b * num_tx + tx) * num_rx + rx) * c;
        for (std::size_t k = 0; k < c; ++k) out[k] = tap_value(row, k);
      }
    }
  };

  if (method_ == delay_method::ls) {
    // A[(b, tx, rx), j] = csi[b, Omega_j, rx, tx]; taps = A pinv^T, one cgemm for the batch that
    // writes the taps in place: A's rows are already in the taps' order.
    const std::size_t num_used = used.size();
    work.resize(rows * num_used);
    const std::span<cf32> a(work.data(), rows * num_used);
    // Row by row of A: its stores run along the row, its loads (one sample's 16 KB) hit L1.
    for (std::size_t b = 0; b < num_samples; ++b) {
      const cf32* sample = csi.data() + b * w * pairs;
      for (std::size_t p = 0; p < pairs; ++p) {
        const std::size_t rx = p / num_tx, tx = p % num_tx;
        cf32* row = a.data() + ((b * num_tx + tx) * num_rx + rx) * num_used;
        for (std::size_t j = 0; j < num_used; ++j) row[j] = sample[static_cast<std::size_t>(used[j]) * pairs + p];
      }
    }
    dsp::gemm_cf32(rows, c, num_used, a, pinv_, /*b_transposed=*/true, taps);
    return;
  }

  // IFFT: x = IDFT(zero-filled centred h); t[k] = (-1)^tap x[tap mod W] / W, tap = first + k.
  work.assign(rows * w, cf32(0.0f));
  for (std::size_t b = 0; b < num_samples; ++b) {
    for (int i : used) {
      const cf32* tone = csi.data() + (b * w + static_cast<std::size_t>(i)) * pairs;
      for (std::size_t p = 0; p < pairs; ++p) work[(b * pairs + p) * w + static_cast<std::size_t>(i)] = tone[p];
    }
  }
  dft_->transform_1d(work, work, w, dsp::dft_direction::inverse);
  const float inv_w = 1.0f / static_cast<float>(w);
  const long first = first_tap_;
  const long wl = static_cast<long>(w);
  scatter(work, w, [&](const cf32* row, std::size_t k) {
    const long tap = first + static_cast<long>(k);
    const float sign = (tap % 2 == 0) ? inv_w : -inv_w;
    return row[static_cast<std::size_t>(((tap % wl) + wl) % wl)] * sign;
  });
}

}  // namespace csipos::features
