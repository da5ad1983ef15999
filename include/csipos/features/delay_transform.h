// SPDX-License-Identifier: MIT
// Delay-domain transform, Eq. (delay_estimation): from the trained tones of h_{n,m} to C taps
//   D[s, k] = exp(-j 2 pi s k / W),  s in Omega_used (subcarrier numbers), k in Gamma
//   t = pinv(D[Omega, Gamma]) h[Omega]                    (least squares, default)
//   t[k] = (1/W) sum_s h[s] exp(+j 2 pi s k / W)          (IFFT of the zero-filled vector)
#pragma once

#include "csipos/core/complex.h"
#include "csipos/core/ofdm_numerology.h"
#include "csipos/dsp/dft.h"
#include "csipos/features/feature_config.h"

#include <memory>
#include <span>
#include <vector>

namespace csipos::features {

/// The transform for one (numerology, Gamma, method); the LS pseudo-inverse is computed once at
/// construction and reused. apply() is const and thread-safe.
class delay_transform {
 public:
  delay_transform(const ofdm_numerology& numerology, int num_taps, int first_tap,
                  delay_method method);

  int num_taps() const { return num_taps_; }
  int first_tap() const { return first_tap_; }
  delay_method method() const { return method_; }

  /// Taps of a batch: `csi` [n, W, MR, MT] -> `taps` [n, MT, MR, C] (per TX antenna m the
  /// matrix T_m with rows n = receive antenna, columns k = tap). `work` is reused scratch.
  /// The LS method runs one OpenBLAS cgemm over the whole batch.
  void apply(std::span<const cf32> csi, std::size_t num_samples, int num_rx, int num_tx,
             std::span<cf32> taps, std::vector<cf32>& work) const;

  /// The LS operator pinv(D[Omega, Gamma]) [C, |Omega|] (empty for the IFFT method).
  const std::vector<cf32>& ls_operator() const { return pinv_; }

 private:
  ofdm_numerology numerology_;
  int num_taps_;
  int first_tap_;
  delay_method method_;
  std::vector<cf32> pinv_;  // [C, |Omega|] row-major
  std::unique_ptr<dsp::dft> dft_;
};

}  // namespace csipos::features
