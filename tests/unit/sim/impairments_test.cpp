// SPDX-License-Identifier: MIT
#include "csipos/core/error.h"
#include "csipos/core/units.h"
#include "csipos/sim/impairments.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

namespace csipos::sim {
namespace {

constexpr int num_rx = 4, num_tx = 2, pairs = num_rx * num_tx;
// Float products of unit rotations: 1e-5 relative is above round-off and far below an error.
constexpr double tolerance = 1e-5;

std::vector<cf32> random_csi(const ofdm_numerology& n, std::uint64_t seed) {
  rng r(seed);
  std::vector<cf32> h(static_cast<std::size_t>(n.num_subcarriers) * pairs);
  for (int i : n.used_subcarriers) {
    for (int p = 0; p < pairs; ++p) h[i * pairs + p] = cf32(r.complex_normal());
  }
  return h;
}

TEST(impairments, timing_offset_is_a_linear_phase_over_subcarriers) {
  const auto n = vht_numerology(80e6);
  const auto h = random_csi(n, 1);
  for (double delay : {0.37, 1.0, 2.5}) {
    auto g = h;
    apply_delay(g, n.num_subcarriers, pairs, delay);
    for (int i : n.used_subcarriers) {
      const double s = subcarrier_number(i, n.num_subcarriers);
      const cf64 expected = std::polar(1.0, -two_pi * s * delay / n.num_subcarriers);
      for (int p = 0; p < pairs; ++p) {
        const cf64 ratio = cf64(g[i * pairs + p]) / cf64(h[i * pairs + p]);
        ASSERT_NEAR(std::abs(ratio - expected), 0.0, tolerance) << i;
      }
    }
  }
}

TEST(impairments, common_phase_and_gain_scale_every_value_alike) {
  const auto n = vht_numerology(20e6);
  const auto h = random_csi(n, 2);
  auto g = h;
  apply_common_phase(g, 1.1);
  apply_gain(g, -6.0);
  const cf64 expected = std::polar(db_to_amplitude(-6.0), 1.1);
  for (int i : n.used_subcarriers) {
    for (int p = 0; p < pairs; ++p) {
      ASSERT_NEAR(std::abs(cf64(g[i * pairs + p]) / cf64(h[i * pairs + p]) - expected), 0.0, tolerance);
    }
  }
}

TEST(impairments, rx_chain_phases_rotate_only_their_own_receive_antenna) {
  const auto n = vht_numerology(20e6);
  const auto h = random_csi(n, 3);
  auto g = h;
  const std::vector<double> phases{0.0, 0.5, 1.0, 3.0};
  apply_rx_chain_phases(g, num_rx, num_tx, phases);
  for (int i : n.used_subcarriers) {
    for (int rx = 0; rx < num_rx; ++rx) {
      for (int tx = 0; tx < num_tx; ++tx) {
        const int k = i * pairs + rx * num_tx + tx;
        ASSERT_NEAR(std::abs(cf64(g[k]) / cf64(h[k]) - std::polar(1.0, phases[rx])), 0.0, tolerance);
      }
    }
  }
}

TEST(impairments, noise_has_the_requested_snr_on_trained_tones_only) {
  const auto n = vht_numerology(80e6);
  const auto h = random_csi(n, 4);  // unit power per trained value
  auto g = h;
  rng r(5);
  const double variance = add_noise(g, n, pairs, 20.0, r);
  EXPECT_NEAR(variance, 0.01, 0.001);  // mean power of 1936 CN(0,1) draws is 1 +- 2.3 %
  double noise = 0.0;
  std::vector<bool> used(n.num_subcarriers, false);
  for (int i : n.used_subcarriers) used[i] = true;
  for (int i = 0; i < n.num_subcarriers; ++i) {
    for (int p = 0; p < pairs; ++p) {
      const auto k = static_cast<std::size_t>(i * pairs + p);
      if (!used[i]) {
        EXPECT_EQ(g[k], cf32(0.0f));
      } else {
        noise += std::norm(g[k] - h[k]);
      }
    }
  }
  const double count = static_cast<double>(n.used_subcarriers.size() * pairs);
  // Mean of `count` exponential draws: relative standard error 1/sqrt(count) = 2.3 %; 5 sigma.
  EXPECT_NEAR(noise / count / variance, 1.0, 5.0 / std::sqrt(count));
}

TEST(impairments, switched_off_impairments_draw_zero_and_leave_others_unchanged) {
  impairment_config all;
  impairment_config no_timing = all;
  no_timing.timing_offset = false;
  rng a(9), b(9);
  const auto pa = draw_packet_impairments(all, a);
  const auto pb = draw_packet_impairments(no_timing, b);
  EXPECT_GT(pa.timing_offset_samples, 0.0);
  EXPECT_EQ(pb.timing_offset_samples, 0.0);
  EXPECT_EQ(pa.common_phase_rad, pb.common_phase_rad);
  EXPECT_EQ(pa.gain_db, pb.gain_db);
  EXPECT_EQ(pa.sfo_slope_samples, pb.sfo_slope_samples);

  impairment_config none{.timing_offset = false, .sampling_rate_offset = false,
                         .common_phase = false, .agc = false, .noise = false,
                         .rx_chain_phase = false};
  rng c(9);
  const auto pc = draw_packet_impairments(none, c);
  EXPECT_EQ(pc.timing_offset_samples + pc.sfo_slope_samples + pc.common_phase_rad + pc.gain_db, 0.0);
  const auto phases = draw_rx_chain_phases(none, 4, c);
  EXPECT_EQ(phases, std::vector<double>(4, 0.0));
  const auto n = vht_numerology(20e6);
  const auto h = random_csi(n, 6);
  auto g = h;
  apply_impairments(g, n, num_rx, num_tx, none, pc, phases, c);
  EXPECT_EQ(g, h);
}

TEST(impairments, drawn_values_stay_in_their_ranges) {
  impairment_config c;
  rng r(10);
  for (int k = 0; k < 1000; ++k) {
    const auto p = draw_packet_impairments(c, r);
    ASSERT_GE(p.timing_offset_samples, 0.0);
    ASSERT_LE(p.timing_offset_samples, c.timing_offset_max_samples);
    ASSERT_LE(std::abs(p.gain_db), c.agc_range_db / 2);
    ASSERT_GE(p.common_phase_rad, 0.0);
    ASSERT_LT(p.common_phase_rad, two_pi);
  }
}

TEST(impairments, validator_names_each_invalid_field) {
  auto expect_invalid = [](impairment_config c, const char* field) {
    EXPECT_THAT([&] { validate(c); }, testing::ThrowsMessage<error>(testing::HasSubstr(field)));
  };
  EXPECT_NO_THROW(validate(impairment_config{}));
  expect_invalid({.timing_offset_max_samples = -1}, "timing_offset_max_samples");
  expect_invalid({.sfo_slope_std_samples = std::nan("")}, "sfo_slope_std_samples");
  expect_invalid({.agc_range_db = -3}, "agc_range_db");
  expect_invalid({.snr_db = 200}, "snr_db");
}

}  // namespace
}  // namespace csipos::sim
