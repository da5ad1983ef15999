// SPDX-License-Identifier: MIT
#include "csipos/features/delay_transform.h"
#include "features_test_support.h"

#include <gtest/gtest.h>

namespace csipos::features {
namespace {

using testing_support::all_tones;
using testing_support::tapped_channel;

TEST(delay_transform, least_squares_recovers_a_c_tap_channel_from_the_trained_tones) {
  // VHT80: 242 trained tones, C = 64; any channel with taps in {0..63} is recovered exactly.
  const auto n = vht_numerology(80e6);
  rng r(1);
  std::vector<cf32> taps_true(64);
  for (auto& t : taps_true) t = cf32(r.complex_normal());
  std::vector<cf32> h(256);
  for (int i : n.used_subcarriers) {
    const double s = subcarrier_number(i, 256);
    cf64 v = 0;
    for (int k = 0; k < 64; ++k) v += cf64(taps_true[k]) * std::polar(1.0, -two_pi * s * k / 256);
    h[i] = cf32(v);
  }
  const delay_transform t(n, 64, 0, delay_method::ls);
  std::vector<cf32> taps(64), work;
  t.apply(h, 1, 1, 1, taps, work);
  for (int k = 0; k < 64; ++k) {
    // Float operator and cgemm: ~1e-6 relative per tap; 1e-4 absolute for unit-variance taps.
    EXPECT_NEAR(std::abs(taps[k] - taps_true[k]), 0.0, 1e-4) << k;
  }
}

// The same on the HE grids up to HE160 (W = 2048, 1992 tones, C = 128: 0.8 us) - and on the 1960
// tones an AX210 reports there once its 32 zeroed pilots are left out.
TEST(delay_transform, least_squares_recovers_c_taps_on_the_he_grids) {
  for (const double bw : {20e6, 80e6, 160e6}) {
    auto n = he_numerology(bw);
    if (bw == 160e6) {  // every 62nd tone untrained, as irregular gaps
      std::vector<int> kept;
      for (std::size_t k = 0; k < n.used_subcarriers.size(); ++k) {
        if (k % 62 != 31) kept.push_back(n.used_subcarriers[k]);
      }
      n.used_subcarriers = kept;
    }
    const int w = n.num_subcarriers, c = n.cp_length;
    rng r(static_cast<std::uint64_t>(bw / 1e6));
    std::vector<cf32> taps_true(static_cast<std::size_t>(c));
    for (auto& t : taps_true) t = cf32(r.complex_normal());
    std::vector<cf32> h(static_cast<std::size_t>(w));
    for (int i : n.used_subcarriers) {
      const double s = subcarrier_number(i, w);
      cf64 v = 0;
      for (int k = 0; k < c; ++k) v += cf64(taps_true[static_cast<std::size_t>(k)]) * std::polar(1.0, -two_pi * s * k / w);
      h[static_cast<std::size_t>(i)] = cf32(v);
    }
    const delay_transform t(n, c, 0, delay_method::ls);
    std::vector<cf32> taps(static_cast<std::size_t>(c)), work;
    t.apply(h, 1, 1, 1, taps, work);
    double worst = 0;
    for (int k = 0; k < c; ++k) worst = std::max(worst, double(std::abs(taps[static_cast<std::size_t>(k)] - taps_true[static_cast<std::size_t>(k)])));
    EXPECT_LT(worst, 1e-3) << "HE" << bw / 1e6 << ", C = " << c;  // float, ~1e-5 relative per tap
  }
}

TEST(delay_transform, window_may_start_before_zero) {
  const auto n = vht_numerology(80e6);
  // A single tap at delay -3 lands in column 5 of the window {-8, ..., 55}.
  const auto h = tapped_channel(n, 1, 1, {-3.0}, 2);
  const delay_transform t(n, 64, -8, delay_method::ls);
  std::vector<cf32> taps(64), work;
  t.apply(h, 1, 1, 1, taps, work);
  for (int k = 0; k < 64; ++k) {
    if (k == 5) EXPECT_GT(std::abs(taps[k]), 0.1);
    else EXPECT_NEAR(std::abs(taps[k]), 0.0, 1e-4) << k;
  }
}

TEST(delay_transform, ifft_equals_least_squares_when_every_tone_is_trained) {
  const auto n = all_tones(64, 16);
  const auto h = tapped_channel(n, 4, 2, {0.0, 3.0, 7.5}, 3);
  const delay_transform ls(n, 16, 0, delay_method::ls), ifft(n, 16, 0, delay_method::ifft);
  std::vector<cf32> a(8 * 16), b(8 * 16), work;
  ls.apply(h, 1, 4, 2, a, work);
  ifft.apply(h, 1, 4, 2, b, work);
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(std::abs(a[i] - b[i]), 0.0, 1e-5) << i;
}

TEST(delay_transform, output_layout_is_tx_then_rx_then_tap) {
  // Give every (rx, tx) pair its own single tap at delay rx + 4 tx; check where it lands.
  const auto n = all_tones(64, 16);
  std::vector<cf32> h(64 * 8);
  for (int i = 0; i < 64; ++i) {
    const double s = subcarrier_number(i, 64);
    for (int rx = 0; rx < 4; ++rx)
      for (int tx = 0; tx < 2; ++tx)
        h[i * 8 + rx * 2 + tx] = cf32(std::polar(1.0, -two_pi * s * (rx + 4 * tx) / 64));
  }
  const delay_transform t(n, 16, 0, delay_method::ls);
  std::vector<cf32> taps(8 * 16), work;
  t.apply(h, 1, 4, 2, taps, work);
  for (int tx = 0; tx < 2; ++tx)
    for (int rx = 0; rx < 4; ++rx)
      EXPECT_NEAR(std::abs(taps[(tx * 4 + rx) * 16 + rx + 4 * tx]), 1.0, 1e-5) << rx << tx;
}

TEST(delay_transform, batches_equal_single_samples_up_to_rounding) {
  const auto n = vht_numerology(80e6);
  std::vector<cf32> batch;
  for (int b = 0; b < 5; ++b) {
    const auto h = tapped_channel(n, 4, 2, {1.0, 5.3}, 10 + b);
    batch.insert(batch.end(), h.begin(), h.end());
  }
  const delay_transform t(n, 64, 0, delay_method::ls);
  std::vector<cf32> all(5 * 8 * 64), one(8 * 64), work;
  t.apply(batch, 5, 4, 2, all, work);
  for (int b = 0; b < 5; ++b) {
    t.apply(std::span<const cf32>(batch).subspan(b * 2048, 2048), 1, 4, 2, one, work);
    // BLAS may block a batch differently from a single sample: equal up to float rounding.
    for (int i = 0; i < 512; ++i) ASSERT_NEAR(std::abs(all[b * 512 + i] - one[i]), 0.0, 1e-5);
  }
}

}  // namespace
}  // namespace csipos::features
