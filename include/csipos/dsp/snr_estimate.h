// SPDX-License-Identifier: MIT
// Blind SNR estimate of measured CSI, with no knowledge of the noise: indoor channels vary
// slowly over adjacent subcarriers (delay spread << symbol time), noise does not. After
// removing the common phase slope (timing offset), the second difference over three
// consecutive trained tones, h[s-1] - 2 h[s] + h[s+1], is nearly pure noise with variance
// 6 sigma^2; what the channel leaves in it scales like (2 pi tau_rms / W)^4 - below -35 dB for
// indoor delay spreads - so the estimate is trustworthy up to about 35-45 dB SNR.
#pragma once

#include "csipos/core/complex.h"
#include "csipos/core/ofdm_numerology.h"

#include <span>

namespace csipos::dsp {

/// Signal power and noise variance per trained value.
struct snr_estimate {
  double signal_power = 0.0;
  double noise_variance = 0.0;
  /// 10 log10(signal / noise); +inf for noise-free input.
  double snr_db() const;
};

/// Estimates over all antenna pairs of one packet. `csi` is [num_subcarriers, num_pairs].
snr_estimate estimate_snr(std::span<const cf32> csi, const ofdm_numerology& numerology,
                          int num_pairs);

}  // namespace csipos::dsp
