// SPDX-License-Identifier: MIT
#include "csipos/features/autocorrelation.h"

#include "csipos/core/check.h"
#include "csipos/dsp/dft.h"

#include <algorithm>

namespace csipos::features {

void autocorrelation_direct(std::span<const cf32> taps, int num_rx, int num_taps,
                            std::span<cf32> out) {
  const int rows = 2 * num_rx, cols = 2 * num_taps;
  CSIPOS_CHECK_EQ(taps.size(), static_cast<std::size_t>(num_rx * num_taps));
  CSIPOS_CHECK_EQ(out.size(), static_cast<std::size_t>(rows * cols));
  // P[n, k] is taps[n, k] inside [MR, C] and 0 in the padding.
  auto p = [&](int n, int k) -> cf64 {
    return (n < num_rx && k < num_taps) ? cf64(taps[static_cast<std::size_t>(n * num_taps + k)]) : 0.0;
  };
  for (int kappa = 0; kappa < rows; ++kappa) {
    for (int tau = 0; tau < cols; ++tau) {
      cf64 sum = 0.0;
      for (int n = 0; n < num_rx; ++n) {
        for (int k = 0; k < num_taps; ++k) {
          sum += p(n, k) * std::conj(p((n + kappa) % rows, (k + tau) % cols));
        }
      }
      out[static_cast<std::size_t>(kappa * cols + tau)] = cf32(sum);
    }
  }
}

void autocorrelation_fft(std::span<const cf32> taps, int num_rx, int num_taps,
                         const dsp::dft& dft, std::span<cf32> out, std::span<cf32> work) {
  const std::size_t rows = 2 * static_cast<std::size_t>(num_rx);
  const std::size_t cols = 2 * static_cast<std::size_t>(num_taps);
  const std::size_t n = rows * cols;
  CSIPOS_CHECK_EQ(taps.size(), static_cast<std::size_t>(num_rx * num_taps));
  CSIPOS_CHECK_EQ(out.size(), n);
  CSIPOS_CHECK(work.size() >= n);
  const std::span<cf32> x = work.first(n);
  std::fill(x.begin(), x.end(), cf32(0.0f));
  for (int r = 0; r < num_rx; ++r) {
    std::copy_n(taps.data() + static_cast<std::size_t>(r * num_taps), num_taps, x.data() + r * cols);
  }
  const std::size_t dims[2] = {rows, cols};
  dft.transform(x, x, dims, dsp::dft_direction::forward);
  for (auto& v : x) v = cf32(std::norm(v), 0.0f);
  dft.transform(x, out, dims, dsp::dft_direction::inverse);
  // R = conj(IDFT(|X|^2)) / N (see the header); the lag sign comes from the conjugate.
  const float inv_n = 1.0f / static_cast<float>(n);
  for (auto& v : out) v = std::conj(v) * inv_n;
}

void autocorrelation_frequency(std::span<const cf32> csi, const ofdm_numerology& numerology,
                               int num_rx, int num_tx, int tx, int num_taps,
                               const dsp::dft& dft, std::span<cf32> out, std::span<cf32> work) {
  const std::size_t w = static_cast<std::size_t>(numerology.num_subcarriers);
  const std::size_t pairs = static_cast<std::size_t>(num_rx * num_tx);
  const std::size_t rows = 2 * static_cast<std::size_t>(num_rx);
  const std::size_t cols = 2 * static_cast<std::size_t>(num_taps);
  CSIPOS_CHECK_EQ(csi.size(), w * pairs);
  CSIPOS_CHECK_EQ(out.size(), rows * cols);
  CSIPOS_CHECK(work.size() >= rows * w && cols <= w);
  // q[kappa row][i] for kappa = -(MR-1)..MR-1 at row kappa mod 2MR; row MR (lag -MR) stays 0.
  const std::span<cf32> q = work.first(rows * w);
  std::fill(q.begin(), q.end(), cf32(0.0f));
  for (int i : numerology.used_subcarriers) {
    const cf32* h = csi.data() + static_cast<std::size_t>(i) * pairs + tx;  // h[n * num_tx]
    for (int kappa = -(num_rx - 1); kappa < num_rx; ++kappa) {
      cf32 sum(0.0f);
      for (int n = std::max(0, -kappa); n < std::min(num_rx, num_rx - kappa); ++n) {
        sum += h[n * num_tx] * std::conj(h[(n + kappa) * num_tx]);
      }
      const std::size_t row = static_cast<std::size_t>((kappa + static_cast<int>(rows)) % static_cast<int>(rows));
      q[row * w + static_cast<std::size_t>(i)] = sum;
    }
  }
  // R[kappa, tau] = sum_s q[s] e^{+j 2 pi s tau / W} = (-1)^tau IDFT(q_centred)[tau mod W].
  dft.transform_1d(q, q, w, dsp::dft_direction::inverse);
  for (std::size_t row = 0; row < rows; ++row) {
    for (int tau = -num_taps; tau < num_taps; ++tau) {
      const std::size_t col = static_cast<std::size_t>((tau + static_cast<int>(cols)) % static_cast<int>(cols));
      const std::size_t src = static_cast<std::size_t>((tau + static_cast<int>(w)) % static_cast<int>(w));
      const float sign = (tau % 2 == 0) ? 1.0f : -1.0f;
      out[row * cols + col] = q[row * w + src] * sign;
    }
  }
}

}  // namespace csipos::features
