// SPDX-License-Identifier: MIT
#include "csipos/core/ofdm_numerology.h"

#include "csipos/core/error.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>

namespace csipos {
namespace {

bool is_used(const ofdm_numerology& n, int s) {
  return std::binary_search(n.used_subcarriers.begin(), n.used_subcarriers.end(),
                            subcarrier_index(s, n.num_subcarriers));
}

TEST(ofdm_numerology, vht80_has_242_tones_with_nulls_and_guards) {
  const auto n = vht_numerology(80e6);
  EXPECT_EQ(n.num_subcarriers, 256);
  EXPECT_EQ(n.cp_length, 64);
  EXPECT_EQ(n.used_subcarriers.size(), 242u);
  for (int s : {-1, 0, 1, -128, -123, 123, 127}) EXPECT_FALSE(is_used(n, s)) << s;
  for (int s : {-122, -2, 2, 11, 39, 75, 103, 122}) EXPECT_TRUE(is_used(n, s)) << s;
  EXPECT_EQ(n.used_subcarriers.front(), 6);  // s = -122
  EXPECT_DOUBLE_EQ(subcarrier_frequency_hz(n, 128), 5.21e9);
}

TEST(ofdm_numerology, vht20_and_vht40_tone_sets) {
  const auto n20 = vht_numerology(20e6);
  EXPECT_EQ(n20.num_subcarriers, 64);
  EXPECT_EQ(n20.used_subcarriers.size(), 56u);
  EXPECT_EQ(n20.cp_length, 16);
  EXPECT_FALSE(is_used(n20, 0));
  EXPECT_TRUE(is_used(n20, 1));
  EXPECT_TRUE(is_used(n20, -28));
  const auto n40 = vht_numerology(40e6);
  EXPECT_EQ(n40.num_subcarriers, 128);
  EXPECT_EQ(n40.used_subcarriers.size(), 114u);
  EXPECT_FALSE(is_used(n40, 1));
  EXPECT_TRUE(is_used(n40, 58));
}

// HE: 4x the tones of VHT on the same band, the 242/484/996/1992 tones the standard (and an
// AX210) reports, symmetric, and C covering the same 0.8 us of delay as VHT at each bandwidth.
TEST(ofdm_numerology, he_tone_plans) {
  const std::pair<double, std::size_t> plans[] = {{20e6, 242}, {40e6, 484}, {80e6, 996}, {160e6, 1992}};
  for (const auto& [bw, tones] : plans) {
    const auto n = he_numerology(bw);
    EXPECT_NO_THROW(validate(n));
    EXPECT_EQ(n.num_subcarriers, static_cast<int>(256 * bw / 20e6));
    EXPECT_DOUBLE_EQ(n.subcarrier_spacing_hz * n.num_subcarriers, bw);  // the same band as VHT's W x 312.5 kHz
    EXPECT_EQ(n.used_subcarriers.size(), tones) << bw;
    EXPECT_DOUBLE_EQ(n.cp_length / bw, vht_numerology(bw).cp_length / bw);  // 0.8 us either way
    for (const int i : n.used_subcarriers) EXPECT_TRUE(is_used(n, -subcarrier_number(i, n.num_subcarriers))) << bw;
    EXPECT_FALSE(is_used(n, 0));
  }
  const auto he20 = he_numerology(20e6);
  for (int s : {-1, 1, 123, -123}) EXPECT_FALSE(is_used(he20, s)) << s;
  for (int s : {-122, -2, 2, 122}) EXPECT_TRUE(is_used(he20, s)) << s;
  const auto he160 = he_numerology(160e6);
  for (int s : {11, 510, 514, 1013}) EXPECT_FALSE(is_used(he160, s)) << s;
  for (int s : {12, 509, 515, 1012}) EXPECT_TRUE(is_used(he160, s)) << s;
}

TEST(ofdm_numerology, unknown_bandwidth_is_an_error) {
  EXPECT_THAT([] { vht_numerology(30e6); },
              testing::ThrowsMessage<error>(testing::HasSubstr("unsupported bandwidth")));
  EXPECT_THAT([] { he_numerology(320e6); },
              testing::ThrowsMessage<error>(testing::HasSubstr("unsupported bandwidth")));
}

TEST(ofdm_numerology, validator_names_each_invalid_field) {
  const auto good = vht_numerology(80e6);
  EXPECT_NO_THROW(validate(good));
  auto expect_invalid = [](ofdm_numerology n, const char* field) {
    EXPECT_THAT([&] { validate(n); }, testing::ThrowsMessage<error>(testing::HasSubstr(field)));
  };
  auto n = good;
  n.carrier_hz = -1;
  expect_invalid(n, "carrier_hz");
  n = good;
  n.bandwidth_hz = 0;
  expect_invalid(n, "bandwidth_hz");
  n = good;
  n.num_subcarriers = 255;
  expect_invalid(n, "num_subcarriers");
  n = good;
  n.subcarrier_spacing_hz = std::nan("");
  expect_invalid(n, "subcarrier_spacing_hz");
  n = good;
  n.used_subcarriers = {};
  expect_invalid(n, "used_subcarriers is empty");
  n = good;
  n.used_subcarriers.back() = 256;
  expect_invalid(n, "used_subcarriers contains 256");
  n = good;
  std::swap(n.used_subcarriers[0], n.used_subcarriers[1]);
  expect_invalid(n, "not strictly ascending");
  n = good;
  n.cp_length = 243;
  expect_invalid(n, "cp_length");
}

}  // namespace
}  // namespace csipos
