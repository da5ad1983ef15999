// SPDX-License-Identifier: MIT
#include "csipos/features/autocorrelation.h"

#include "csipos/core/check.h"
#include "csipos/core/vector_clones.h"
#include "csipos/dsp/dft.h"

#include <algorithm>
#include <complex>
#include <numbers>

namespace csipos::features {

namespace {

// acc += w y for a row y of n complex values (interleaved), acc split in real and imaginary parts.
CSIPOS_VECTOR_CLONES void add_scaled_row(const float* y, float w_re, float w_im, std::size_t n, float* acc_re, float* acc_im) {
  for (std::size_t k = 0; k < n; ++k) {
    const float a = y[2 * k], b = y[2 * k + 1];
    acc_re[k] += a * w_re - b * w_im;
    acc_im[k] += a * w_im + b * w_re;
  }
}

// out[2 k] = (re[k]^2 + im[k]^2) scale: every other float, the real or imaginary parts of a
// complex row.
CSIPOS_VECTOR_CLONES void store_power(const float* re, const float* im, std::size_t n, float scale, float* out) {
  for (std::size_t k = 0; k < n; ++k) out[2 * k] = (re[k] * re[k] + im[k] * im[k]) * scale;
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
  // w^j = e^{-j 2 pi j / 2MR}, j = 0..2MR-1, computed in double.
  const int rows = 2 * num_rx;
  for (int j = 0; j < rows; ++j) twiddles_.push_back(cf32(std::polar(1.0, -2.0 * std::numbers::pi * j / rows)));
}

std::size_t autocorrelation_fft::work_size() const {
  const std::size_t rows = 2 * static_cast<std::size_t>(num_rx_), cols = 2 * static_cast<std::size_t>(num_taps_);
  const std::size_t mt = static_cast<std::size_t>(num_tx_), pairs = (mt + 1) / 2;
  // The delay rows [MT, MR, 2C], the TX pairs' power arrays [pairs, 2MR, 2C], and one row's
  // antenna sums (2C complex values, split in real and imaginary parts).
  return mt * static_cast<std::size_t>(num_rx_) * cols + pairs * rows * cols + cols;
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
  const std::size_t rows = 2 * mr, cols = 2 * c, n = rows * cols, pairs = (mt + 1) / 2;
  CSIPOS_CHECK_EQ(taps.size(), mt * mr * c);
  CSIPOS_CHECK(work.size() >= work_size());
  const std::span<cf32> y = work.first(mt * mr * cols);
  const std::span<cf32> z = work.subspan(mt * mr * cols, pairs * n);
  const std::span<cf32> sums = work.subspan(mt * mr * cols + pairs * n, cols);
  // Delay axis: every receive row's C taps, zero-padded to 2C, in one batched transform.
  for (std::size_t row = 0; row < mt * mr; ++row) {
    std::copy_n(taps.data() + row * c, c, y.data() + row * cols);
    std::fill_n(y.data() + row * cols + c, c, cf32(0.0f));
  }
  dft.transform_1d(y, y, cols, dsp::dft_direction::forward);
  // Each TX antenna's half of its pair is scaled to unit power (1 / its taps' energy, undone after
  // the FFT), so that its rounding does not scale with a much stronger partner's: a blocked
  // antenna 30 dB down would otherwise keep 3 digits fewer.
  // Cheap beside the FFTs, so computed where it is needed rather than kept.
  auto unit = [&](std::size_t m) {
    const float* v = reinterpret_cast<const float*>(taps.data() + m * mr * c);
    float e[4] = {0, 0, 0, 0};  // independent sums, so the loop does not wait on one addition
    for (std::size_t i = 0; i < 2 * mr * c; i += 4) {
      for (std::size_t l = 0; l < 4 && i + l < 2 * mr * c; ++l) e[l] += v[i + l] * v[i + l];
    }
    const float energy = (e[0] + e[1]) + (e[2] + e[3]);
    return energy > 0 ? 1.0f / energy : 1.0f;
  };
  // Antenna axis: the 2MR-point DFT of each delay column, whose rows MR..2MR-1 are 0, as sums
  // along the rows - X_m[kappa, k] = sum_{r < MR} w^(kappa r) Y_m[r, k], w = e^{-j 2 pi / 2MR} -
  // then the power |X|^2 scaled, TX antenna m's into the real part of pair m / 2 and m + 1's into
  // its imaginary part. No transposes, every loop along a row of 2C delays.
  // With an odd MT the last pair has no partner: its imaginary half is 0 (work is reused).
  if (mt % 2 == 1) std::fill(z.begin() + static_cast<std::ptrdiff_t>((pairs - 1) * n), z.end(), cf32(0.0f));
  float* acc_re = reinterpret_cast<float*>(sums.data());
  float* acc_im = acc_re + cols;
  for (std::size_t m = 0; m < mt; ++m) {
    const float unit_m = unit(m);
    const float* ym = reinterpret_cast<const float*>(y.data() + m * mr * cols);
    float* zm = reinterpret_cast<float*>(z.data() + (m / 2) * n) + (m % 2);  // re or im of each value
    for (std::size_t kappa = 0; kappa < rows; ++kappa) {
      std::fill_n(acc_re, 2 * cols, 0.0f);
      for (std::size_t r = 0; r < mr; ++r) {
        const cf32 w = twiddles_[(kappa * r) % rows];
        add_scaled_row(ym + 2 * r * cols, w.real(), w.imag(), cols, acc_re, acc_im);
      }
      store_power(acc_re, acc_im, cols, unit_m, zm + 2 * kappa * cols);
    }
  }
  const std::size_t dims[2] = {rows, cols};
  dft.transform(z, z, dims, dsp::dft_direction::forward);
  // Z = F(P_m) + j F(P_m+1), each F(P) Hermitian: F(P_m)[k] = (Z[k] + conj Z[-k]) / 2 and
  // F(P_m+1)[k] = (Z[k] - conj Z[-k]) / 2j, indices negated modulo (2MR, 2C); then / N and the
  // scale undone.
  for (std::size_t m = 0; m < mt; m += 2) {
    const float* zq = reinterpret_cast<const float*>(z.data() + (m / 2) * n);
    const bool partner = m + 1 < mt;
    const float fa = 0.5f / (static_cast<float>(n) * unit(m));
    const float fb = partner ? 0.5f / (static_cast<float>(n) * unit(m + 1)) : 0.0f;
    for (std::size_t kappa = 0; kappa < rows; ++kappa) {
      const float* za = zq + 2 * kappa * cols;
      const float* zb = zq + 2 * ((rows - kappa) % rows) * cols;  // row -kappa
      for (std::size_t tau = 0; tau < cols; ++tau) {
        const std::size_t neg = tau == 0 ? 0 : cols - tau;
        // a = Z[kappa, tau], b = conj Z[-kappa, -tau]
        const float ar = za[2 * tau], ai = za[2 * tau + 1], br = zb[2 * neg], bi = -zb[2 * neg + 1];
        store(m, kappa * cols + tau, (ar + br) * fa, (ai + bi) * fa);
        // (a - b) / 2j = -j (a - b) / 2
        if (partner) store(m + 1, kappa * cols + tau, (ai - bi) * fb, -(ar - br) * fb);
      }
    }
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
