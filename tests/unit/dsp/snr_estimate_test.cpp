// SPDX-License-Identifier: MIT
#include "csipos/core/rng.h"
#include "csipos/core/units.h"
#include "csipos/dsp/snr_estimate.h"

#include <gtest/gtest.h>

#include <cmath>

namespace csipos::dsp {
namespace {

// A 4-path indoor-like channel (delays 0-60 ns after a 2.5-sample timing offset) at a known SNR.
std::vector<cf32> noisy_channel(const ofdm_numerology& n, int pairs, double snr_db,
                                std::uint64_t seed) {
  rng r(seed);
  std::vector<cf32> h(static_cast<std::size_t>(n.num_subcarriers) * pairs);
  const double delays_s[4] = {0.0, 12e-9, 31e-9, 60e-9};
  const double timing_s = 2.5 / n.bandwidth_hz;
  for (int p = 0; p < pairs; ++p) {
    cf64 gains[4];
    for (auto& g : gains) g = r.complex_normal(0.25);
    for (int i : n.used_subcarriers) {
      const double f = subcarrier_number(i, n.num_subcarriers) * n.subcarrier_spacing_hz;
      cf64 v = 0.0;
      for (int k = 0; k < 4; ++k) v += gains[k] * std::polar(1.0, -two_pi * f * (delays_s[k] + timing_s));
      h[i * pairs + p] = cf32(v);
    }
  }
  double power = 0.0;
  for (int i : n.used_subcarriers)
    for (int p = 0; p < pairs; ++p) power += std::norm(h[i * pairs + p]);
  power /= static_cast<double>(n.used_subcarriers.size() * pairs);
  for (int i : n.used_subcarriers)
    for (int p = 0; p < pairs; ++p) h[i * pairs + p] += cf32(r.complex_normal(power / db_to_power(snr_db)));
  return h;
}

TEST(snr_estimate, recovers_the_snr_of_an_indoor_channel_within_one_db) {
  const auto n = vht_numerology(80e6);
  for (double snr : {5.0, 15.0, 25.0, 30.0}) {
    const auto h = noisy_channel(n, 8, snr, 1);
    // 1936 noise values: the estimate's own spread is ~0.1 dB; 1 dB allows the model error.
    EXPECT_NEAR(estimate_snr(h, n, 8).snr_db(), snr, 1.0) << snr;
  }
}

TEST(snr_estimate, noise_free_input_has_a_high_snr) {
  const auto n = vht_numerology(80e6);
  const auto h = noisy_channel(n, 2, 200.0, 2);
  EXPECT_GT(estimate_snr(h, n, 2).snr_db(), 40.0);
}

}  // namespace
}  // namespace csipos::dsp
