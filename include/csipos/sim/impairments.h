// SPDX-License-Identifier: MIT
// Transceiver impairments applied to a clean frequency response, each a pure function on
// csi [num_subcarriers, num_rx, num_tx] in centred subcarrier order. Per packet and AP: timing
// offset, sampling-rate-offset slope, residual CFO / common phase, AGC gain, AWGN. Per campaign
// and AP: one phase offset per receive chain.
#pragma once

#include "csipos/core/complex.h"
#include "csipos/core/ofdm_numerology.h"
#include "csipos/core/rng.h"

#include <span>
#include <vector>

namespace csipos::sim {

/// Which impairments are on, and their strengths. Every field can be switched off on its own.
struct impairment_config {
  /// Frame-start (timing) error, uniform in [0, timing_offset_max_samples] per packet [samples
  /// at the channel's sampling rate, fractional]; >= 0. A receiver starts its FFT window inside
  /// the cyclic prefix, so the error delays the channel.
  bool timing_offset = true;
  double timing_offset_max_samples = 3.0;
  /// Residual sampling-rate offset: for one training symbol it acts as an extra linear phase
  /// over subcarriers, N(0, sfo_slope_std_samples^2) per packet [samples]; >= 0.
  bool sampling_rate_offset = true;
  double sfo_slope_std_samples = 0.05;
  /// Residual carrier-frequency offset and phase-noise: a common phase uniform in [0, 2 pi).
  bool common_phase = true;
  /// Automatic gain control: a common gain uniform in +-agc_range_db/2 [dB]; >= 0.
  bool agc = true;
  double agc_range_db = 6.0;
  /// Additive white Gaussian noise on trained tones at snr_db relative to the packet's mean
  /// power per trained tone and antenna pair [dB].
  bool noise = true;
  double snr_db = 30.0;
  /// One phase per receive chain, uniform in [0, 2 pi), fixed for a campaign (the radio's
  /// phase-locked loops settle differently at each start-up).
  bool rx_chain_phase = true;
};

/// Checks ranges; throws csipos::error naming the field.
void validate(const impairment_config& config);

/// The impairments of one packet at one AP.
struct packet_impairments {
  double timing_offset_samples = 0.0;
  double sfo_slope_samples = 0.0;
  double common_phase_rad = 0.0;
  double gain_db = 0.0;
};

/// Draws one packet's impairments (fields that are off stay 0).
packet_impairments draw_packet_impairments(const impairment_config& config, rng& engine);

/// Draws a campaign's receive-chain phases [num_rx] (all 0 when rx_chain_phase is off).
std::vector<double> draw_rx_chain_phases(const impairment_config& config, int num_rx,
                                         rng& engine);

/// Delay by `delay_samples` (fractional): H[s] *= exp(-j 2 pi s delay / W), s = i - W/2.
void apply_delay(std::span<cf32> csi, int num_subcarriers, int num_antenna_pairs,
                 double delay_samples);
/// H *= exp(j phase).
void apply_common_phase(std::span<cf32> csi, double phase_rad);
/// H *= 10^(gain_db / 20).
void apply_gain(std::span<cf32> csi, double gain_db);
/// H[:, n, :] *= exp(j phases[n]).
void apply_rx_chain_phases(std::span<cf32> csi, int num_rx, int num_tx,
                           std::span<const double> phases_rad);
/// Adds CN(0, P / 10^(snr_db/10)) to trained tones, P = mean |H|^2 over trained tones and
/// antenna pairs. Returns the noise variance used.
double add_noise(std::span<cf32> csi, const ofdm_numerology& numerology, int num_antenna_pairs,
                 double snr_db, rng& engine);

/// All per-packet impairments in the order a receiver sees them: chain phases, delay (timing +
/// SFO), common phase, gain, then noise.
void apply_impairments(std::span<cf32> csi, const ofdm_numerology& numerology, int num_rx,
                       int num_tx, const impairment_config& config,
                       const packet_impairments& packet, std::span<const double> rx_phases_rad,
                       rng& noise_engine);

}  // namespace csipos::sim
