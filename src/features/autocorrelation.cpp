// SPDX-License-Identifier: MIT
#include "csipos/features/autocorrelation.h"

#include "csipos/core/check.h"
#include "csipos/core/vector_clones.h"
#include "csipos/dsp/dft.h"

#include <algorithm>
#include <complex>

namespace csipos::features {

namespace {

// acc[s] += a[s] conj(b[s]) for s < n, a, b and acc interleaved complex values.
CSIPOS_VECTOR_CLONES void add_conjugate_products_interleaved(const float* a, const float* b, std::size_t n, float* acc) {
  for (std::size_t s = 0; s < n; ++s) {
    const float ar = a[2 * s], ai = a[2 * s + 1], br = b[2 * s], bi = b[2 * s + 1];
    acc[2 * s] += ar * br + ai * bi;
    acc[2 * s + 1] += ai * br - ar * bi;
  }
}

// sum[s] += a[s] conj(b[s]) for s < n, on split real and imaginary parts.
CSIPOS_VECTOR_CLONES void add_conjugate_products(const float* a_re, const float* a_im, const float* b_re, const float* b_im, std::size_t n,
                                                 float* sum_re, float* sum_im) {
  for (std::size_t s = 0; s < n; ++s) {
    sum_re[s] += a_re[s] * b_re[s] + a_im[s] * b_im[s];
    sum_im[s] += a_im[s] * b_re[s] - a_re[s] * b_im[s];
  }
}

CSIPOS_VECTOR_CLONES void interleave(const float* re, const float* im, std::size_t n, cf32* out) {
  float* o = reinterpret_cast<float*>(out);
  for (std::size_t s = 0; s < n; ++s) {
    o[2 * s] = re[s];
    o[2 * s + 1] = im[s];
  }
}

}  // namespace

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

autocorrelation_fft::autocorrelation_fft(int num_tx, int num_rx, int num_taps)
    : num_tx_(num_tx), num_rx_(num_rx), num_taps_(num_taps) {
  CSIPOS_CHECK(num_tx >= 1 && num_rx >= 1 && num_taps >= 1);
}

std::size_t autocorrelation_fft::work_size() const {
  // The delay rows Y [MT, MR, 2C] and the lag rows S [MT, MR, 2C].
  return 2 * static_cast<std::size_t>(num_tx_) * static_cast<std::size_t>(num_rx_) * 2 * static_cast<std::size_t>(num_taps_);
}

void autocorrelation_fft::operator()(std::span<const cf32> taps, const dsp::dft& dft, std::span<cf32> out,
                                     std::span<cf32> work) const {
  const std::size_t n = 4 * static_cast<std::size_t>(num_rx_) * static_cast<std::size_t>(num_taps_);
  CSIPOS_CHECK_EQ(out.size(), static_cast<std::size_t>(num_tx_) * n);
  float* o = reinterpret_cast<float*>(out.data());
  compute(taps, dft, work, [&](std::size_t m, std::size_t i, float re, float im) {
    o[2 * (m * n + i)] = re;
    o[2 * (m * n + i) + 1] = im;
  });
}

void autocorrelation_fft::operator()(std::span<const cf32> taps, const dsp::dft& dft, split_lags out,
                                     std::span<cf32> work) const {
  const std::size_t n = 4 * static_cast<std::size_t>(num_rx_) * static_cast<std::size_t>(num_taps_);
  const std::size_t extent = (static_cast<std::size_t>(num_tx_) - 1) * out.stride + n;
  CSIPOS_CHECK(out.stride >= n && out.re.size() >= extent && out.im.size() >= extent,
               "stride {}, {} and {} floats for {} TX antennas' {} lags", out.stride, out.re.size(), out.im.size(),
               num_tx_, n);
  compute(taps, dft, work, [&](std::size_t m, std::size_t i, float re, float im) {
    out.re[m * out.stride + i] = re;
    out.im[m * out.stride + i] = im;
  });
}

template <typename Store>
void autocorrelation_fft::compute(std::span<const cf32> taps, const dsp::dft& dft, std::span<cf32> work,
                                  Store&& store) const {
  const std::size_t mt = static_cast<std::size_t>(num_tx_), mr = static_cast<std::size_t>(num_rx_);
  const std::size_t c = static_cast<std::size_t>(num_taps_);
  const std::size_t rows = 2 * mr, cols = 2 * c;
  CSIPOS_CHECK_EQ(taps.size(), mt * mr * c);
  CSIPOS_CHECK(work.size() >= work_size());
  const std::span<cf32> y = work.first(mt * mr * cols);
  const std::span<cf32> lag = work.subspan(mt * mr * cols, mt * mr * cols);
  // Delay axis: every receive row's C taps, zero-padded to 2C, in one batched transform.
  for (std::size_t row = 0; row < mt * mr; ++row) {
    std::copy_n(taps.data() + row * c, c, y.data() + row * cols);
    std::fill_n(y.data() + row * cols + c, c, cf32(0.0f));
  }
  dft.transform_1d(y, y, cols, dsp::dft_direction::forward);
  // Antenna axis, per lag kappa = 0..MR-1 (the rows kappa < 0 are conjugates, below, and the
  // padding makes row MR 0): S_m,kappa[f] = sum_{n + kappa < MR} Y_m,n[f] conj(Y_m,n+kappa[f]),
  // whose transform along the delay axis is R_m[kappa, .] times 2C:
  //   sum_k P[n, k] conj(P[n + kappa, k + tau]) = FFT(Y_n conj(Y_n+kappa))[tau] / 2C.
  // MR (MR + 1) / 2 products per delay bin and TX antenna, each along a row.
  for (std::size_t m = 0; m < mt; ++m) {
    const float* ym = reinterpret_cast<const float*>(y.data() + m * mr * cols);
    for (std::size_t kappa = 0; kappa < mr; ++kappa) {
      float* acc = reinterpret_cast<float*>(lag.data() + (m * mr + kappa) * cols);
      std::fill_n(acc, 2 * cols, 0.0f);
      for (std::size_t n = 0; n + kappa < mr; ++n) {
        add_conjugate_products_interleaved(ym + 2 * n * cols, ym + 2 * (n + kappa) * cols, cols, acc);
      }
    }
  }
  dft.transform_1d(lag, lag, cols, dsp::dft_direction::forward);
  // Row kappa mod 2MR holds lag kappa; the negative lags' rows are the positive lags' conjugates
  // with the delay reversed, R[-kappa, -tau] = conj R[kappa, tau]; row MR (lag -MR) is 0.
  const float scale = 1.0f / static_cast<float>(cols);
  for (std::size_t m = 0; m < mt; ++m) {
    for (std::size_t kappa = 0; kappa < mr; ++kappa) {
      const cf32* r = lag.data() + (m * mr + kappa) * cols;
      for (std::size_t tau = 0; tau < cols; ++tau) store(m, kappa * cols + tau, r[tau].real() * scale, r[tau].imag() * scale);
      if (kappa == 0) continue;
      const std::size_t neg = (rows - kappa) * cols;
      store(m, neg, r[0].real() * scale, -r[0].imag() * scale);
      for (std::size_t tau = 1; tau < cols; ++tau) store(m, neg + tau, r[cols - tau].real() * scale, -r[cols - tau].imag() * scale);
    }
    for (std::size_t tau = 0; tau < cols; ++tau) store(m, mr * cols + tau, 0.0f, 0.0f);
  }
}

std::size_t autocorrelation_frequency_work_size(int num_rx, std::size_t num_subcarriers) {
  // q [MR, W] complex, the antennas' rows [2 MR, W] and the lag sums [2, W] as floats.
  return static_cast<std::size_t>(num_rx) * num_subcarriers + static_cast<std::size_t>(num_rx) * num_subcarriers + num_subcarriers;
}

namespace {

// The frequency-domain lags of TX antenna `tx`, value by value: store(flat index in [2MR, 2C], re, im).
template <typename Store>
void frequency_lags(std::span<const cf32> csi, const ofdm_numerology& numerology, int num_rx, int num_tx, int tx,
                    int num_taps, const dsp::dft& dft, std::span<cf32> work, Store&& store) {
  const std::size_t w = static_cast<std::size_t>(numerology.num_subcarriers);
  const std::size_t mr = static_cast<std::size_t>(num_rx), mt = static_cast<std::size_t>(num_tx);
  const std::size_t rows = 2 * mr, c = static_cast<std::size_t>(num_taps), cols = 2 * c;
  CSIPOS_CHECK_EQ(csi.size(), w * mr * mt);
  CSIPOS_CHECK(work.size() >= autocorrelation_frequency_work_size(num_rx, w) && cols <= w);
  // Only the lags kappa = 0..MR-1 are computed: the products are Hermitian in the lag,
  // q[-kappa][s] = conj q[kappa][s], so R[-kappa, tau] = conj R[kappa, -tau] (below) - half the
  // products and half the transforms.
  // The antennas' values are first laid out as rows over the tones (real parts [MR, W], then
  // imaginary parts [MR, W]; untrained tones 0), so that each lag's products run along a row, W
  // tones at a time, in plain float arithmetic the compiler vectorises.
  const std::span<cf32> q = work.first(mr * w);
  float* h_re = reinterpret_cast<float*>(work.data() + mr * w);
  float* h_im = h_re + mr * w;
  std::fill_n(h_re, 2 * mr * w, 0.0f);
  const float* values = reinterpret_cast<const float*>(csi.data()) + 2 * static_cast<std::size_t>(tx);
  for (std::size_t n = 0; n < mr; ++n) {
    const float* antenna = values + 2 * n * mt;
    for (int i : numerology.used_subcarriers) {
      const std::size_t at = static_cast<std::size_t>(i);
      h_re[n * w + at] = antenna[2 * at * mr * mt];
      h_im[n * w + at] = antenna[2 * at * mr * mt + 1];
    }
  }
  // q[kappa][s] = sum_n h[n][s] conj(h[n + kappa][s]), the real and imaginary parts summed
  // separately (in the work space behind the rows), then interleaved for the transform.
  float* sum_re = h_im + mr * w;
  float* sum_im = sum_re + w;
  for (std::size_t kappa = 0; kappa < mr; ++kappa) {
    std::fill_n(sum_re, 2 * w, 0.0f);
    for (std::size_t n = 0; n + kappa < mr; ++n) {
      add_conjugate_products(h_re + n * w, h_im + n * w, h_re + (n + kappa) * w, h_im + (n + kappa) * w, w, sum_re, sum_im);
    }
    interleave(sum_re, sum_im, w, q.data() + kappa * w);
  }
  // R[kappa, tau] = sum_s q[s] e^{+j 2 pi s tau / W} = (-1)^tau IDFT(q_centred)[tau mod W].
  dft.transform_1d(q, q, w, dsp::dft_direction::inverse);
  // Row kappa mod 2MR holds lag kappa, columns tau mod 2C the delays -C..C-1; row MR (lag -MR)
  // is 0. The negative lags' rows are the positive lags' conjugates with the delay reversed.
  auto sign = [](std::size_t tau) { return tau % 2 == 0 ? 1.0f : -1.0f; };  // (-1)^tau = (-1)^-tau
  for (std::size_t kappa = 0; kappa < mr; ++kappa) {
    const cf32* qk = q.data() + kappa * w;
    const std::size_t pos = kappa * cols;  // lag +kappa
    for (std::size_t tau = 0; tau < c; ++tau) store(pos + tau, qk[tau].real() * sign(tau), qk[tau].imag() * sign(tau));
    for (std::size_t t = 1; t <= c; ++t) store(pos + cols - t, qk[w - t].real() * sign(t), qk[w - t].imag() * sign(t));  // tau = -t
    if (kappa == 0) continue;
    const std::size_t neg = (rows - kappa) * cols;  // lag -kappa: conj R[kappa, -tau]
    store(neg, qk[0].real(), -qk[0].imag());
    for (std::size_t tau = 1; tau < c; ++tau) {  // -tau = -1..-(C-1)
      store(neg + tau, qk[w - tau].real() * sign(tau), -qk[w - tau].imag() * sign(tau));
    }
    for (std::size_t t = 1; t <= c; ++t) store(neg + cols - t, qk[t].real() * sign(t), -qk[t].imag() * sign(t));  // tau = -t
  }
  for (std::size_t tau = 0; tau < cols; ++tau) store(mr * cols + tau, 0.0f, 0.0f);
}

}  // namespace

void autocorrelation_frequency(std::span<const cf32> csi, const ofdm_numerology& numerology,
                               int num_rx, int num_tx, int tx, int num_taps,
                               const dsp::dft& dft, std::span<cf32> out, std::span<cf32> work) {
  CSIPOS_CHECK_EQ(out.size(), 4 * static_cast<std::size_t>(num_rx) * static_cast<std::size_t>(num_taps));
  frequency_lags(csi, numerology, num_rx, num_tx, tx, num_taps, dft, work,
                 [&](std::size_t i, float re, float im) { out[i] = cf32(re, im); });
}

void autocorrelation_frequency(std::span<const cf32> csi, const ofdm_numerology& numerology,
                               int num_rx, int num_tx, int tx, int num_taps,
                               const dsp::dft& dft, std::span<float> re, std::span<float> im, std::span<cf32> work) {
  const std::size_t n = 4 * static_cast<std::size_t>(num_rx) * static_cast<std::size_t>(num_taps);
  CSIPOS_CHECK(re.size() == n && im.size() == n);
  frequency_lags(csi, numerology, num_rx, num_tx, tx, num_taps, dft, work, [&](std::size_t i, float r, float m) {
    re[i] = r;
    im[i] = m;
  });
}

}  // namespace csipos::features
