// SPDX-License-Identifier: MIT
#include "csipos/sim/impairments.h"

#include "csipos/core/check.h"
#include "csipos/core/error.h"
#include "csipos/core/units.h"

#include <cmath>

namespace csipos::sim {

void validate(const impairment_config& c) {
  auto nonnegative = [](double v, const char* field) {
    if (!(v >= 0.0) || !std::isfinite(v)) raise("impairment_config::{} = {}; must be >= 0", field, v);
  };
  nonnegative(c.timing_offset_max_samples, "timing_offset_max_samples");
  nonnegative(c.sfo_slope_std_samples, "sfo_slope_std_samples");
  nonnegative(c.agc_range_db, "agc_range_db");
  if (!std::isfinite(c.snr_db) || c.snr_db < -20.0 || c.snr_db > 100.0) {
    raise("impairment_config::snr_db = {}; must be in [-20, 100]", c.snr_db);
  }
}

packet_impairments draw_packet_impairments(const impairment_config& c, rng& engine) {
  // Draw every value even when its impairment is off, so switching one impairment off does not
  // change the random values of the others.
  packet_impairments p;
  const double timing = engine.uniform(0.0, c.timing_offset_max_samples);
  const double sfo = c.sfo_slope_std_samples * engine.normal();
  const double phase = engine.uniform(0.0, two_pi);
  const double gain = engine.uniform(-0.5, 0.5) * c.agc_range_db;
  if (c.timing_offset) p.timing_offset_samples = timing;
  if (c.sampling_rate_offset) p.sfo_slope_samples = sfo;
  if (c.common_phase) p.common_phase_rad = phase;
  if (c.agc) p.gain_db = gain;
  return p;
}

std::vector<double> draw_rx_chain_phases(const impairment_config& c, int num_rx, rng& engine) {
  std::vector<double> phases(static_cast<std::size_t>(num_rx), 0.0);
  for (auto& p : phases) {
    const double v = engine.uniform(0.0, two_pi);
    if (c.rx_chain_phase) p = v;
  }
  return phases;
}

void apply_delay(std::span<cf32> csi, int num_subcarriers, int num_antenna_pairs,
                 double delay_samples) {
  CSIPOS_CHECK_EQ(csi.size(), static_cast<std::size_t>(num_subcarriers) * num_antenna_pairs);
  if (delay_samples == 0.0) return;
  // exp(-j 2 pi s delay / W) by recursion over tones in double (error ~1e-14 after W steps).
  const double step = -two_pi * delay_samples / num_subcarriers;
  const cf64 step_rot(std::cos(step), std::sin(step));
  cf64 rot = std::polar(1.0, step * subcarrier_number(0, num_subcarriers));
  for (int i = 0; i < num_subcarriers; ++i, rot *= step_rot) {
    const cf32 r(rot);
    for (int p = 0; p < num_antenna_pairs; ++p) csi[static_cast<std::size_t>(i) * num_antenna_pairs + p] *= r;
  }
}

void apply_common_phase(std::span<cf32> csi, double phase_rad) {
  if (phase_rad == 0.0) return;
  const cf32 rot(std::polar(1.0, phase_rad));
  for (auto& h : csi) h *= rot;
}

void apply_gain(std::span<cf32> csi, double gain_db) {
  if (gain_db == 0.0) return;
  const float g = static_cast<float>(db_to_amplitude(gain_db));
  for (auto& h : csi) h *= g;
}

void apply_rx_chain_phases(std::span<cf32> csi, int num_rx, int num_tx,
                           std::span<const double> phases_rad) {
  CSIPOS_CHECK_EQ(phases_rad.size(), static_cast<std::size_t>(num_rx));
  const std::size_t pairs = static_cast<std::size_t>(num_rx) * num_tx;
  CSIPOS_CHECK(csi.size() % pairs == 0);
  std::vector<cf32> rot(static_cast<std::size_t>(num_rx));
  for (int n = 0; n < num_rx; ++n) rot[n] = cf32(std::polar(1.0, phases_rad[n]));
  for (std::size_t tone = 0; tone < csi.size(); tone += pairs) {
    for (int n = 0; n < num_rx; ++n) {
      for (int m = 0; m < num_tx; ++m) csi[tone + static_cast<std::size_t>(n * num_tx + m)] *= rot[n];
    }
  }
}

double add_noise(std::span<cf32> csi, const ofdm_numerology& numerology, int num_antenna_pairs,
                 double snr_db, rng& engine) {
  const std::size_t pairs = static_cast<std::size_t>(num_antenna_pairs);
  CSIPOS_CHECK_EQ(csi.size(), static_cast<std::size_t>(numerology.num_subcarriers) * pairs);
  double power = 0.0;
  for (int i : numerology.used_subcarriers) {
    for (std::size_t p = 0; p < pairs; ++p) power += std::norm(csi[i * pairs + p]);
  }
  power /= static_cast<double>(numerology.used_subcarriers.size() * pairs);
  const double variance = power / db_to_power(snr_db);
  for (int i : numerology.used_subcarriers) {
    for (std::size_t p = 0; p < pairs; ++p) csi[i * pairs + p] += cf32(engine.complex_normal(variance));
  }
  return variance;
}

void apply_impairments(std::span<cf32> csi, const ofdm_numerology& numerology, int num_rx,
                       int num_tx, const impairment_config& config,
                       const packet_impairments& packet, std::span<const double> rx_phases_rad,
                       rng& noise_engine) {
  apply_rx_chain_phases(csi, num_rx, num_tx, rx_phases_rad);
  apply_delay(csi, numerology.num_subcarriers, num_rx * num_tx,
              packet.timing_offset_samples + packet.sfo_slope_samples);
  apply_common_phase(csi, packet.common_phase_rad);
  apply_gain(csi, packet.gain_db);
  if (config.noise) add_noise(csi, numerology, num_rx * num_tx, config.snr_db, noise_engine);
}

}  // namespace csipos::sim
