// SPDX-License-Identifier: MIT
#include "csipos/core/error.h"
#include "csipos/pipeline/augmentation.h"
#include "csipos/features/extractor.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

namespace csipos::pipeline {
namespace {

// A random frequency-selective 4 x 2 channel on VHT80's trained tones.
std::vector<cf32> random_channel(const ofdm_numerology& n, rng& r) {
  std::vector<cf32> h(static_cast<std::size_t>(n.num_subcarriers) * 8, cf32{});
  for (const int s : n.used_subcarriers) {
    for (std::size_t p = 0; p < 8; ++p) {
      h[static_cast<std::size_t>(s) * 8 + p] = cf32(static_cast<float>(r.normal()), static_cast<float>(r.normal()));
    }
  }
  return h;
}

TEST(augmentation, a_pure_delay_leaves_the_offset_invariant_features_unchanged) {
  const auto n = vht_numerology(80e6);
  rng r(1);
  const auto h = random_channel(n, r);
  auto delayed = h;
  augmentation_config c{.enabled = true, .rx_gain_std_db = 0.0, .snr_db = 80.0, .delay_max_samples = 3.0};
  augment_row(delayed, n, 4, 2, c, r);
  features::feature_config fc;
  fc.type = features::feature_type::autocorr_freq;
  const features::feature_extractor x(fc, n, 4, 2);
  std::vector<float> a(x.num_features()), b(x.num_features());
  std::vector<std::uint8_t> valid(1);
  x.extract(h, 1, a, valid);
  x.extract(delayed, 1, b, valid);
  double diff = 0.0, norm = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) diff += (a[i] - b[i]) * (a[i] - b[i]), norm += a[i] * a[i];
  EXPECT_LT(std::sqrt(diff / norm), 1e-3);  // 80 dB of noise and float rounding
  // ... while the channel itself moved.
  double moved = 0.0;
  for (std::size_t i = 0; i < h.size(); ++i) moved += std::norm(h[i] - delayed[i]);
  EXPECT_GT(moved, 1.0);
}

TEST(augmentation, gains_per_receive_antenna_and_noise_have_the_configured_strengths) {
  const auto n = vht_numerology(80e6);
  rng r(2);
  augmentation_config gains{.enabled = true, .rx_gain_std_db = 2.0, .snr_db = 80.0, .delay_max_samples = 0.0};
  augmentation_config noise{.enabled = true, .rx_gain_std_db = 0.0, .snr_db = 20.0, .delay_max_samples = 0.0};
  double sum = 0.0, sum2 = 0.0, error = 0.0, power = 0.0;
  int count = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const auto h = random_channel(n, r);
    auto g = h;
    augment_row(g, n, 4, 2, gains, r);
    const auto s = static_cast<std::size_t>(n.used_subcarriers[0]);
    for (std::size_t rx = 0; rx < 4; ++rx) {
      // One gain per RX antenna: both TX columns and every tone scale alike.
      const double db = 20.0 * std::log10(std::abs(g[s * 8 + rx * 2]) / std::abs(h[s * 8 + rx * 2]));
      const double other = 20.0 * std::log10(std::abs(g[s * 8 + rx * 2 + 1]) / std::abs(h[s * 8 + rx * 2 + 1]));
      EXPECT_NEAR(db, other, 0.05);  // up to the 80 dB noise
      sum += db, sum2 += db * db, ++count;
    }
    auto w = h;
    augment_row(w, n, 4, 2, noise, r);
    for (std::size_t i = 0; i < h.size(); ++i) error += std::norm(w[i] - h[i]), power += std::norm(h[i]);
  }
  const double mean = sum / count, std_db = std::sqrt(sum2 / count - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.4);
  EXPECT_NEAR(std_db, 2.0, 0.25);
  EXPECT_NEAR(10.0 * std::log10(power / error), 20.0, 0.2);
}

TEST(augmentation, the_validator_names_the_flag) {
  EXPECT_THAT([] { validate(augmentation_config{.rx_gain_std_db = -1.0}); },
              testing::ThrowsMessage<error>(testing::HasSubstr("augmentation_config::rx_gain_std_db = -1; must be in [0, 20]")));
  EXPECT_THAT([] { validate(augmentation_config{.snr_db = 100.0}); },
              testing::ThrowsMessage<error>(testing::HasSubstr("augmentation_config::snr_db = 100; must be in [0, 80]")));
}

}  // namespace
}  // namespace csipos::pipeline
