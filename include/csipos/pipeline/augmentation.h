// SPDX-License-Identifier: MIT
// Training-time augmentation (beyond the paper). A campaign sees each position once, with one
// draw of the receiver's impairments. The offset-invariant features are exactly invariant to the
// timing offset and the common phase, but not to what differs between receive chains (gain),
// the noise, or a residual sampling-rate offset's slope for the paper's LS features. Before
// every epoch the training rows' CSI gets fresh draws of those, and the features are extracted
// again, so the network sees the same position under many receivers and cannot fit the one draw
// it was given. Validation rows stay as measured.
#pragma once

#include "csipos/core/complex.h"
#include "csipos/core/ofdm_numerology.h"
#include "csipos/core/rng.h"

#include <span>
#include <type_traits>

namespace csipos::pipeline {

struct augmentation_config {
  /// Whether training rows are augmented (off: the paper's training).
  bool enabled = false;
  /// Gain per receive antenna and row, N(0, rx_gain_std_db^2) [dB], >= 0: chain-to-chain gain
  /// mismatch and per-chain AGC, which per-TX normalisation does not remove. In [0, 20].
  double rx_gain_std_db = 1.0;
  /// Extra white noise on the trained tones at this SNR relative to the row's mean power per
  /// tone and antenna pair [dB], in [0, 80]; the measured rows already carry their own noise.
  double snr_db = 30.0;
  /// Extra delay per row, uniform in [0, delay_max_samples] [samples], in [0, 16]: timing jitter and
  /// sampling-rate-offset slope (the offset-invariant features ignore it; the LS ones do not).
  double delay_max_samples = 0.5;

  bool operator==(const augmentation_config&) const = default;
};

/// The field list of augmentation_config (core/fields.h).
template <typename Visitor, typename Config>
  requires std::is_same_v<std::remove_const_t<Config>, augmentation_config>
void visit_fields(Visitor& v, Config& c) {
  v.field("enabled", c.enabled,
          {.flag = "--augment",
           .help = "fresh receiver-gain, noise and delay draws on the training rows every epoch (beyond the paper)"});
  v.field("rx_gain_std_db", c.rx_gain_std_db,
          {.flag = "--augment-gain-db", .help = "--augment: gain per RX antenna, std [dB]", .min = 0, .max = 20});
  v.field("snr_db", c.snr_db, {.flag = "--augment-snr-db", .help = "--augment: SNR of the extra noise [dB]", .min = 0, .max = 80});
  v.field("delay_max_samples", c.delay_max_samples,
          {.flag = "--augment-delay", .help = "--augment: extra delay, up to [samples]", .min = 0, .max = 16});
}

/// Checks ranges; throws csipos::error naming the field ("augmentation_config::snr_db = 120; ...").
void validate(const augmentation_config& config);

/// One fresh draw applied to one row's CSI [W, MR, MT] (centred order) in place.
void augment_row(std::span<cf32> csi, const ofdm_numerology& numerology, int num_rx, int num_tx,
                 const augmentation_config& config, rng& engine);

}  // namespace csipos::pipeline
