// SPDX-License-Identifier: MIT
// Invariances and shapes of the feature vectors (docs/features.md derives each).
#include "csipos/core/error.h"
#include "csipos/features/extractor.h"
#include "csipos/features/feature_vector.h"
#include "features_test_support.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

namespace csipos::features {
namespace {

using testing_support::all_tones;
using testing_support::cosine;
using testing_support::delay_by;
using testing_support::tapped_channel;

// Float pipelines: identical inputs up to a unit rotation agree to ~1e-6 per entry.
constexpr double float_tolerance = 1e-5;

std::vector<float> features_of(const feature_config& c, const ofdm_numerology& n,
                               const std::vector<cf32>& h, int mr = 4, int mt = 2) {
  const feature_extractor x(c, n, mr, mt);
  std::vector<float> f(x.num_features());
  std::uint8_t valid = 0;
  x.extract(h, 1, f, std::span<std::uint8_t>(&valid, 1));
  EXPECT_EQ(valid, 1);
  return f;
}

void expect_equal(const std::vector<float>& a, const std::vector<float>& b, double tol) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_NEAR(a[i], b[i], tol) << i;
}

struct type_case {
  feature_type type;
  delay_method delay;
};

class every_feature_type : public testing::TestWithParam<type_case> {};

TEST_P(every_feature_type, is_unit_norm_and_sized_as_documented) {
  const auto n = vht_numerology(80e6);
  feature_config c{.type = GetParam().type, .delay = GetParam().delay};
  const auto f = features_of(c, n, tapped_channel(n, 4, 2, {0.3, 4.0, 9.7}, 1));
  EXPECT_EQ(f.size(), c.type == feature_type::beamspace ? 512u : 4096u);
  double norm = 0;
  for (float v : f) norm += double(v) * v;
  EXPECT_NEAR(norm, 1.0, 1e-5);
}

TEST_P(every_feature_type, invariant_to_global_phase_and_common_gain) {
  const auto n = vht_numerology(80e6);
  feature_config c{.type = GetParam().type, .delay = GetParam().delay};
  auto h = tapped_channel(n, 4, 2, {0.3, 4.0, 9.7}, 2);
  const auto f = features_of(c, n, h);
  for (auto& x : h) x *= cf32(std::polar(3.7, 2.1));
  expect_equal(f, features_of(c, n, h), float_tolerance);
}

TEST_P(every_feature_type, per_tx_vectors_are_each_unit_norm) {
  const auto n = vht_numerology(80e6);
  feature_config c{.type = GetParam().type, .delay = GetParam().delay, .per_tx = true};
  const auto f = features_of(c, n, tapped_channel(n, 4, 2, {1.0, 2.0}, 3));
  const std::size_t half = f.size() / 2;
  for (int m = 0; m < 2; ++m) {
    double norm = 0;
    for (std::size_t i = 0; i < half; ++i) norm += double(f[m * half + i]) * f[m * half + i];
    EXPECT_NEAR(norm, 1.0, 1e-5);
  }
}

INSTANTIATE_TEST_SUITE_P(types, every_feature_type,
                         testing::Values(type_case{feature_type::autocorr, delay_method::ls},
                                         type_case{feature_type::autocorr, delay_method::ifft},
                                         type_case{feature_type::autocorr_freq, delay_method::ls},
                                         type_case{feature_type::beamspace, delay_method::ls}));

// A dataset of another cp_length gives another feature count when the taps follow it: the
// mismatch message then names the cause.
TEST(features, the_taps_hint_names_the_cp_length_only_when_the_taps_follow_it) {
  ofdm_numerology n;
  n.cp_length = 16;
  EXPECT_THAT(taps_hint(feature_config{}, n), testing::HasSubstr("the delay taps follow the dataset's cp_length (16)"));
  EXPECT_EQ(taps_hint(feature_config{.num_taps = 8}, n), "");
}

TEST(features, autocorr_is_exactly_invariant_to_an_integer_timing_offset) {
  // Sparse channel with taps well inside the window, every tone trained: shifting by an integer
  // number of samples moves the taps inside the window, and the linear autocorrelation of
  // shifted taps is unchanged.
  const auto n = all_tones(256, 64);
  auto h = tapped_channel(n, 4, 2, {2.0, 5.0, 11.0, 20.0}, 4);
  for (auto delay_kind : {delay_method::ls, delay_method::ifft}) {
    feature_config c{.type = feature_type::autocorr, .delay = delay_kind};
    const auto f = features_of(c, n, h);
    for (int shift : {1, 3, 17}) {
      auto g = h;
      delay_by(g, 256, 8, shift);
      expect_equal(f, features_of(c, n, g), float_tolerance);
    }
  }
}

TEST(features, autocorr_freq_is_invariant_to_any_real_timing_offset) {
  const auto n = vht_numerology(80e6);  // the real tone set: guards, DC nulls
  auto h = tapped_channel(n, 4, 2, {0.4, 3.3, 8.9, 15.2}, 5);
  feature_config c{.type = feature_type::autocorr_freq};
  const auto f = features_of(c, n, h);
  for (double offset : {0.25, 0.5, 1.7, 3.0, -2.2}) {
    auto g = h;
    delay_by(g, 256, 8, offset);
    expect_equal(f, features_of(c, n, g), float_tolerance);
  }
}

TEST(features, paper_autocorr_is_only_approximately_invariant_to_a_fractional_offset) {
  // Documents the limitation the offset-invariant variant removes (docs/features.md).
  // Taps 5 samples into the window: a half-sample offset leaks band-limited tails out of the
  // window (measured cosine ~0.91); taps at the window's edge fare far worse (~0.29).
  const auto n = vht_numerology(80e6);
  feature_config c{.type = feature_type::autocorr};
  auto inside = tapped_channel(n, 4, 2, {5.0, 8.0, 13.0}, 6);
  auto at_edge = tapped_channel(n, 4, 2, {0.0, 3.0, 8.0}, 6);
  auto similarity = [&](std::vector<cf32> h) {
    const auto f = features_of(c, n, h);
    delay_by(h, 256, 8, 0.5);
    return cosine(f, features_of(c, n, h));
  };
  const double sim_inside = similarity(inside), sim_edge = similarity(at_edge);
  EXPECT_LT(sim_inside, 0.99);
  EXPECT_GT(sim_inside, 0.8);
  EXPECT_LT(sim_edge, sim_inside);
}

TEST(features, compact_form_is_an_isometry_of_the_full_vector) {
  const auto n = vht_numerology(80e6);
  const auto h1 = tapped_channel(n, 4, 2, {0.5, 6.0}, 7), h2 = tapped_channel(n, 4, 2, {1.5, 3.0}, 8);
  for (auto type : {feature_type::autocorr, feature_type::autocorr_freq}) {
    feature_config full{.type = type, .per_tx = true}, compact{.type = type, .per_tx = true, .compact = true};
    const auto a = features_of(full, n, h1), b = features_of(full, n, h2);
    const auto ca = features_of(compact, n, h1), cb = features_of(compact, n, h2);
    EXPECT_EQ(ca.size(), a.size() / 2);
    double dot_full = 0, dot_compact = 0;
    for (std::size_t i = 0; i < a.size(); ++i) dot_full += double(a[i]) * b[i];
    for (std::size_t i = 0; i < ca.size(); ++i) dot_compact += double(ca[i]) * cb[i];
    EXPECT_NEAR(dot_compact, dot_full, 1e-5);
  }
}

TEST(features, vector_order_is_real_parts_then_imaginary_parts_over_tx_lag_lag) {
  // With MT = 2 and per-AP normalisation, [Re r_0; Re r_1; Im r_0; Im r_1] / norm, and the
  // per-TX vectors are the same blocks normalised alone.
  const auto n = vht_numerology(80e6);
  const auto h = tapped_channel(n, 4, 2, {0.5, 2.5, 7.0}, 9);
  const auto joint = features_of({.type = feature_type::autocorr}, n, h);
  const auto split = features_of({.type = feature_type::autocorr, .per_tx = true}, n, h);
  const std::size_t lags = 1024;
  // Ratios of the Re block of TX 1 in both layouts must be one common scale.
  const double scale = joint[lags + 3] / split[2 * lags + 3];
  for (std::size_t i = 0; i < lags; ++i) {
    ASSERT_NEAR(joint[lags + i], scale * split[2 * lags + i], 1e-5);          // Re r_1
    ASSERT_NEAR(joint[3 * lags + i], scale * split[3 * lags + i], 1e-5);      // Im r_1
  }
}

TEST(features, all_zero_and_non_finite_samples_are_flagged_never_nan) {
  const auto n = vht_numerology(80e6);
  const feature_extractor x({}, n, 4, 2, 2);
  std::vector<cf32> csi(4 * 2048);
  const auto good = tapped_channel(n, 4, 2, {1.0}, 10);
  std::copy(good.begin(), good.end(), csi.begin());
  std::copy(good.begin(), good.end(), csi.begin() + 3 * 2048);
  csi[3 * 2048 + 20 * 8] = cf32(std::nanf(""), 0.0f);  // sample 3 has a NaN; sample 1, 2 zero
  std::vector<float> f(4 * x.num_features());
  std::vector<std::uint8_t> valid(4);
  EXPECT_EQ(x.extract(csi, 4, f, valid), 1u);
  EXPECT_EQ(valid, (std::vector<std::uint8_t>{1, 0, 0, 0}));
  for (float v : f) ASSERT_TRUE(std::isfinite(v));
}

TEST(features, thread_count_does_not_change_the_result) {
  const auto n = vht_numerology(80e6);
  std::vector<cf32> csi;
  for (int b = 0; b < 37; ++b) {
    const auto h = tapped_channel(n, 4, 2, {0.2 * b, 3.0}, 20 + b);
    csi.insert(csi.end(), h.begin(), h.end());
  }
  for (auto type : {feature_type::autocorr, feature_type::autocorr_freq, feature_type::beamspace}) {
    const feature_extractor one({.type = type}, n, 4, 2, 1), two({.type = type}, n, 4, 2, 2);
    std::vector<float> a(37 * one.num_features()), b(a.size());
    std::vector<std::uint8_t> va(37), vb(37);
    one.extract(csi, 37, a, va);
    two.extract(csi, 37, b, vb);
    std::size_t differing = 0, first_diff = a.size();
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (a[i] != b[i]) {
        ++differing;
        first_diff = std::min(first_diff, i);
      }
    }
    EXPECT_EQ(differing, 0u) << to_string(type) << ": first at sample " << first_diff / one.num_features()
                             << " feature " << first_diff % one.num_features();
  }
}

TEST(features, odd_tx_counts_give_each_packet_its_own_features_for_any_thread_count) {
  // With an odd MT one TX antenna has no FFT partner; its buffers are reused packet after packet.
  const auto n = vht_numerology(80e6);
  for (int mt : {1, 3}) {
    std::vector<cf32> csi;
    for (int b = 0; b < 70; ++b) {
      const auto h = tapped_channel(n, 4, mt, {0.2 * b, 3.0}, 50 + b);
      csi.insert(csi.end(), h.begin(), h.end());
    }
    const feature_extractor one({.type = feature_type::autocorr}, n, 4, mt, 1),
        two({.type = feature_type::autocorr}, n, 4, mt, 2);
    const std::size_t f = one.num_features();
    std::vector<float> a(70 * f), b(a.size()), alone(f);
    std::vector<std::uint8_t> va(70), vb(70), v1(1);
    one.extract(csi, 70, a, va);
    two.extract(csi, 70, b, vb);
    EXPECT_EQ(a, b) << "MT " << mt;
    // The last packet extracted on its own equals its row in the batch, bit for bit.
    const std::size_t row = csi.size() / 70;
    one.extract(std::span<const cf32>(csi).subspan(69 * row, row), 1, alone, v1);
    EXPECT_TRUE(std::equal(alone.begin(), alone.end(), a.begin() + 69 * static_cast<std::ptrdiff_t>(f))) << "MT " << mt;
    EXPECT_EQ(std::count(va.begin(), va.end(), 1), 70) << "MT " << mt;
  }
}

TEST(features, config_validator_names_each_invalid_field) {
  const auto n = vht_numerology(80e6);
  auto expect_invalid = [&](feature_config c, const char* text) {
    EXPECT_THAT([&] { validate(c, n, 4, 2); },
                testing::ThrowsMessage<error>(testing::HasSubstr(text)));
  };
  EXPECT_NO_THROW(validate(feature_config{}, n, 4, 2));
  expect_invalid({.num_taps = 300}, "feature_config::num_taps = 300");
  expect_invalid({.num_taps = -2}, "feature_config::num_taps = -2");
  expect_invalid({.first_tap = 200}, "feature_config::first_tap = 200");
  expect_invalid({.type = feature_type::beamspace, .compact = true}, "compact applies to autocorr");
  expect_invalid({.type = feature_type::autocorr_freq, .num_taps = 200}, "2 C <= W");
  EXPECT_THAT([] { feature_type_from_string("raw"); },
              testing::ThrowsMessage<error>(testing::HasSubstr("unknown feature type 'raw'")));
}

}  // namespace
}  // namespace csipos::features
