// SPDX-License-Identifier: MIT
#include "csipos/pipeline/augmentation.h"

#include "csipos/core/check.h"
#include "csipos/core/error.h"
#include "csipos/core/fields.h"
#include "csipos/sim/impairments.h"

#include <cmath>

namespace csipos::pipeline {

void validate(const augmentation_config& c) {
  field_validator v("augmentation_config");
  visit_fields(v, c);
}

void augment_row(std::span<cf32> csi, const ofdm_numerology& numerology, int num_rx, int num_tx,
                 const augmentation_config& config, rng& engine) {
  const auto w = static_cast<std::size_t>(numerology.num_subcarriers);
  const auto mr = static_cast<std::size_t>(num_rx), mt = static_cast<std::size_t>(num_tx);
  CSIPOS_CHECK(csi.size() == w * mr * mt);
  if (config.rx_gain_std_db > 0.0) {
    for (std::size_t n = 0; n < mr; ++n) {
      const auto g = static_cast<float>(std::pow(10.0, config.rx_gain_std_db * engine.normal() / 20.0));
      for (std::size_t s = 0; s < w; ++s) {
        for (std::size_t m = 0; m < mt; ++m) csi[(s * mr + n) * mt + m] *= g;
      }
    }
  }
  if (config.delay_max_samples > 0.0) {
    sim::apply_delay(csi, numerology.num_subcarriers, num_rx * num_tx, engine.uniform(0.0, config.delay_max_samples));
  }
  sim::add_noise(csi, numerology, num_rx * num_tx, config.snr_db, engine);
}

}  // namespace csipos::pipeline
