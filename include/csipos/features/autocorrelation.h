// SPDX-License-Identifier: MIT
// The instantaneous 2-D autocorrelation over receive antennas and delay taps,
// Eq. (autocorrelation_features), with indices taken modulo the zero-padded size:
//   P = T zero-padded from [MR, C] to [2MR, 2C]
//   R[kappa, tau] = sum_n sum_k P[n, k] conj(P[(n + kappa) mod 2MR, (k + tau) mod 2C])
// i.e. the full linear autocorrelation; row kappa >= MR holds lag kappa - 2MR, likewise tau.
// And the frequency-domain variant (docs/features.md, "Offset-invariant variant"), exactly invariant to timing offsets:
//   q_kappa[s] = sum_n H_n[s] conj(H_{n+kappa}[s]),  R[kappa, tau] = sum_s q_kappa[s] e^{+j2pi s tau/W}
// stored in the same [2MR, 2C] modular layout (row kappa = -MR is identically 0).
#pragma once

#include "csipos/core/complex.h"
#include "csipos/core/ofdm_numerology.h"

#include <span>

namespace csipos::dsp {
class dft;
}

namespace csipos::features {

/// Direct O(MR^2 C^2) evaluation of R from taps [MR, C] into out [2MR, 2C]. Reference for tests.
void autocorrelation_direct(std::span<const cf32> taps, int num_rx, int num_taps,
                            std::span<cf32> out);

/// The same R for every TX antenna of one packet, by zero-padded FFT without the work the
/// padding and the symmetry make redundant:
///   - along the delay axis only the MR rows that hold taps are transformed (rows MR..2MR-1 of
///     P are 0): Y_n = FFT(P[n, .]), every TX antenna's rows in one batch;
///   - along the antenna axis the lags are sums of products of those rows,
///     S_kappa = sum_{n + kappa < MR} Y_n conj(Y_n+kappa), and R[kappa, .] = FFT(S_kappa) / 2C,
///     for kappa = 0..MR-1 only: R[-kappa, -tau] = conj R[kappa, tau], and row MR is 0.
/// That is 2 MR transforms of 2C points per TX antenna, against 4 MR of them and 4 C of 2MR points
/// for transforming its padded [2MR, 2C] array twice. Each packet is transformed alone, so its
/// features never depend on its neighbours, and each TX antenna alone, so a weak one keeps its
/// digits beside a strong partner.
class autocorrelation_fft {
 public:
  autocorrelation_fft(int num_tx, int num_rx, int num_taps);

  /// taps [MT, MR, C] -> out [MT, 2MR, 2C]; `work` holds at least work_size() values.
  void operator()(std::span<const cf32> taps, const dsp::dft& dft, std::span<cf32> out,
                  std::span<cf32> work) const;
  /// The same lags with their real and imaginary parts apart, straight into a feature vector's
  /// layout. The values are those of the complex form, bit for bit.
  struct split_lags {
    /// Re R_m [2MR, 2C] at re[m * stride ...], Im R_m at im[m * stride ...].
    std::span<float> re, im;
    /// Floats from TX antenna m's lags to m + 1's: >= 4 MR C.
    std::size_t stride;
  };
  void operator()(std::span<const cf32> taps, const dsp::dft& dft, split_lags out, std::span<cf32> work) const;
  std::size_t work_size() const;

 private:
  // The lags, value by value: store(m, flat index in [2MR, 2C], re, im).
  template <typename Store>
  void compute(std::span<const cf32> taps, const dsp::dft& dft, std::span<cf32> work, Store&& store) const;

  int num_tx_, num_rx_, num_taps_;
};

/// Frequency-domain variant for TX antenna `tx` of one packet's csi [W, MR, MT], keeping delay
/// lags -C..C-1, into out [2MR, 2C]. `work` is scratch of at least
/// autocorrelation_frequency_work_size(MR, W) values.
void autocorrelation_frequency(std::span<const cf32> csi, const ofdm_numerology& numerology,
                               int num_rx, int num_tx, int tx, int num_taps,
                               const dsp::dft& dft, std::span<cf32> out, std::span<cf32> work);
/// The same lags with their real and imaginary parts apart (re, im [2MR, 2C] each), bit for bit.
void autocorrelation_frequency(std::span<const cf32> csi, const ofdm_numerology& numerology,
                               int num_rx, int num_tx, int tx, int num_taps,
                               const dsp::dft& dft, std::span<float> re, std::span<float> im, std::span<cf32> work);
std::size_t autocorrelation_frequency_work_size(int num_rx, std::size_t num_subcarriers);

}  // namespace csipos::features
