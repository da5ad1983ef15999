// SPDX-License-Identifier: MIT
#include "csipos/core/error.h"
#include "csipos/live/report_message.h"

#include <gmock/gmock.h>
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>

namespace csipos::live {
namespace {

using testing::HasSubstr;

device_report sample(bool maps = false, int dims = 2) {
  device_report r;
  r.site = "lab-7";
  r.ap = "AP1";
  r.device = "02:00:00:00:00:01";
  r.time_s = 1765000000.25;
  r.sequence = 4095;
  r.model_id = 0x0123456789abcdefull;
  r.grid_id = 0xfedcba9876543210ull;
  r.dims = dims;
  for (int m = 0; m < 2; ++m) {
    tx_estimate t;
    t.tx = m;
    t.mean = dims == 2 ? std::vector<double>{1.5 + m, -2.25} : std::vector<double>{1.5 + m, -2.25, 0.75};
    t.covariance = dims == 2 ? std::vector<double>{0.04, 0.01, 0.01, 0.09}
                             : std::vector<double>{0.04, 0.01, 0.0, 0.01, 0.09, 0.0, 0.0, 0.0, 0.25};
    if (maps) t.map = {0.125f, 0.5f, 0.25f, 0.125f};
    r.tx.push_back(t);
  }
  return r;
}

void expect_same(const device_report& a, const device_report& b) {
  EXPECT_EQ(a.site, b.site);
  EXPECT_EQ(a.ap, b.ap);
  EXPECT_EQ(a.device, b.device);
  EXPECT_EQ(std::bit_cast<std::uint64_t>(a.time_s), std::bit_cast<std::uint64_t>(b.time_s));
  EXPECT_EQ(a.sequence, b.sequence);
  EXPECT_EQ(a.model_id, b.model_id);
  EXPECT_EQ(a.grid_id, b.grid_id);
  EXPECT_EQ(a.dims, b.dims);
  EXPECT_EQ(a.calibrated, b.calibrated);
  ASSERT_EQ(a.tx.size(), b.tx.size());
  for (std::size_t i = 0; i < a.tx.size(); ++i) {
    EXPECT_EQ(a.tx[i].tx, b.tx[i].tx);
    EXPECT_EQ(a.tx[i].mean, b.tx[i].mean);
    EXPECT_EQ(a.tx[i].covariance, b.tx[i].covariance);
    EXPECT_EQ(a.tx[i].map, b.tx[i].map);
  }
}

TEST(report_message, round_trips_exactly_with_and_without_maps_in_2_and_3_dims) {
  for (const bool maps : {false, true}) {
    for (const int dims : {2, 3}) {
      for (const bool calibrated : {false, true}) {
        auto r = sample(maps, dims);
        r.calibrated = calibrated;
        const auto bytes = encode_report(r);
        EXPECT_EQ(bytes[6], (maps ? 1 : 0) | (calibrated ? 2 : 0));  // the flags, as the header comment has them
        const auto got = decode_report(bytes);
        ASSERT_TRUE(got.report) << got.reject_reason;
        EXPECT_TRUE(got.reject_reason.empty());
        expect_same(*got.report, r);
      }
    }
  }
}

// A network of every TX antenna is its own receiver (TX byte 255), beside one of TX 0.
TEST(report_message, a_network_of_every_tx_antenna_is_its_own_receiver) {
  auto r = sample();
  r.tx[1].tx = std::nullopt;
  const auto got = decode_report(encode_report(r));
  ASSERT_TRUE(got.report) << got.reject_reason;
  expect_same(*got.report, r);
  EXPECT_EQ(got.report->receiver(1), (receiver_id{.ap = "AP1", .tx = std::nullopt}));
  EXPECT_EQ(got.report->receiver(0), (receiver_id{.ap = "AP1", .tx = 0}));
  r.tx[0].tx = std::nullopt;
  EXPECT_THAT([&] { encode_report(r); }, testing::ThrowsMessage<error>(testing::HasSubstr("TX index repeated")));
}

// Compact: 36 bytes of header (magic and version, dims, TX count, flags, time, sequence, model
// id, grid id), the names with their lengths, and 41 bytes per TX antenna in 2-D.
TEST(report_message, is_compact) {
  const auto r = sample();
  EXPECT_EQ(encode_report(r).size(), 4 + 4 + 8 + 4 + 8 + 8 + (1 + 5) + (1 + 3) + (1 + 17) + 2 * (1 + 16 + 24));
}

// A version 1 report (an agent not yet upgraded) is version 2 without the grid id: it still
// decodes, with grid id 0 ("no one grid"), every other field as sent.
TEST(report_message, a_version_1_report_decodes_without_its_grid) {
  for (const bool maps : {false, true}) {
    auto r = sample(maps);
    auto v1 = encode_report(r);
    v1[3] = 1;
    v1.erase(v1.begin() + 28, v1.begin() + 36);
    const auto got = decode_report(v1);
    ASSERT_TRUE(got.report) << got.reject_reason;
    r.grid_id = 0;
    expect_same(*got.report, r);
  }
}

TEST(report_message, the_encoder_refuses_what_the_decoder_would_reject) {
  auto r = sample();
  r.tx[1].covariance = {1.0, 2.0, 2.0, 1.0};  // indefinite
  EXPECT_THAT([&] { encode_report(r); }, testing::ThrowsMessage<error>(HasSubstr("covariance not positive semi-definite")));
  r = sample();
  r.site = "lab/7";
  EXPECT_THAT([&] { encode_report(r); }, testing::ThrowsMessage<error>(HasSubstr("invalid site name")));
}

// A map on one grid point has covariance 0, a map on a line a singular one: both are valid.
TEST(report_message, accepts_zero_and_singular_covariances) {
  auto r = sample();
  r.tx[0].covariance = {0.0, 0.0, 0.0, 0.0};
  r.tx[1].covariance = {0.04, 0.02, 0.02, 0.01};  // rank 1: a ridge along (2, 1)
  const auto got = decode_report(encode_report(r));
  ASSERT_TRUE(got.report) << got.reject_reason;
  // A float32 map's moments round by ~1e-6 (1 + |mean|^2) m^2 (moment_rounding_m2): a variance
  // that rounding put just below 0 is a map's, a larger negative one is no covariance.
  r.tx[1].covariance = {-3e-7, 0.0, 0.0, 0.01};
  ASSERT_TRUE(decode_report(encode_report(r)).report);
  r.tx[1].covariance = {0.04, 0.021, 0.021, 0.01};  // beyond rounding: indefinite
  EXPECT_THAT([&] { encode_report(r); }, testing::ThrowsMessage<error>(HasSubstr("not positive semi-definite")));
}

// Byte offsets in sample()'s encoding.
constexpr std::size_t dims_at = 4, num_tx_at = 5, flags_at = 6, time_at = 8, sequence_at = 16, site_len_at = 36;
constexpr std::size_t first_tx_at = 36 + 6 + 4 + 18, first_mean_at = first_tx_at + 1, first_cov_at = first_mean_at + 16;

void put_f64(std::vector<std::uint8_t>& b, std::size_t at, double v) { std::memcpy(b.data() + at, &v, 8); }

// Every way a payload can be wrong is rejected with its own reason; none throws or crashes.
TEST(report_message, rejects_each_kind_of_malformed_payload_with_its_reason) {
  const auto good = encode_report(sample());
  const auto good_maps = encode_report(sample(true));
  const std::size_t maps_at = good_maps.size() - 2 * 4 * sizeof(float);  // first map entry
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct kind {
    const char* what;
    std::function<void(std::vector<std::uint8_t>&)> damage;
    std::string_view reason;
    bool with_maps = false;
  };
  const std::vector<kind> kinds = {
      {"empty", [](auto& b) { b.clear(); }, "not a csipos report"},
      {"other magic", [](auto& b) { b[0] = '{'; }, "not a csipos report"},
      {"version 3", [](auto& b) { b[3] = 3; }, "unsupported version"},
      {"version 0", [](auto& b) { b[3] = 0; }, "unsupported version"},
      {"header cut", [](auto& b) { b.resize(12); }, "truncated"},
      {"cut in the names", [](auto& b) { b.resize(site_len_at + 3); }, "truncated"},
      {"cut in a moment", [](auto& b) { b.resize(b.size() - 5); }, "truncated"},
      {"one byte more", [](auto& b) { b.push_back(0); }, "trailing bytes"},
      {"dims 4", [](auto& b) { b[dims_at] = 4; }, "dims not 2 or 3"},
      {"no TX", [](auto& b) { b[num_tx_at] = 0; }, "TX count not 1..8"},
      {"9 TX", [](auto& b) { b[num_tx_at] = 9; }, "TX count not 1..8"},
      {"unknown flag", [](auto& b) { b[flags_at] |= 4; }, "unknown flags"},
      {"unknown high flag", [](auto& b) { b[flags_at + 1] |= 0x80; }, "unknown flags"},
      {"NaN time", [&](auto& b) { put_f64(b, time_at, nan); }, "time not finite and >= 0"},
      {"negative time", [](auto& b) { put_f64(b, time_at, -1.0); }, "time not finite and >= 0"},
      {"sequence 4096", [](auto& b) { b[sequence_at] = 0; b[sequence_at + 1] = 0x10; }, "sequence beyond 4095"},
      {"site length 0", [](auto& b) { b[site_len_at] = 0; }, "truncated"},  // the rest is misread and runs out
      {"site with '/'", [](auto& b) { b[site_len_at + 4] = '/'; }, "invalid site name"},
      {"AP with a space", [](auto& b) { b[site_len_at + 7] = ' '; }, "invalid AP name"},
      {"device with '#'", [](auto& b) { b[site_len_at + 11] = '#'; }, "invalid device name"},
      {"TX index 8", [](auto& b) { b[first_tx_at] = 8; }, "TX index not 0..7"},
      {"TX index 254", [](auto& b) { b[first_tx_at] = 254; }, "TX index not 0..7"},
      {"TX index repeated", [](auto& b) { b[first_tx_at] = 1; }, "TX index repeated"},
      {"infinite mean", [](auto& b) { put_f64(b, first_mean_at, HUGE_VAL); }, "mean not finite"},
      {"NaN covariance", [&](auto& b) { put_f64(b, first_cov_at + 8, nan); }, "covariance not finite"},
      {"negative variance", [](auto& b) { put_f64(b, first_cov_at, -0.04); }, "covariance not positive semi-definite"},
      {"indefinite covariance", [](auto& b) { put_f64(b, first_cov_at + 8, 0.07); }, "covariance not positive semi-definite"},
      {"map of 0 cells", [](auto& b) { std::memset(b.data() + b.size() - 36, 0, 4); }, "map size not 1..65536", true},
      {"map of 70,000 cells", [](auto& b) { const std::uint32_t n = 70000; std::memcpy(b.data() + b.size() - 36, &n, 4); },
       "map size not 1..65536", true},
      {"map cut", [](auto& b) { b.resize(b.size() - 4); }, "truncated", true},
      {"negative probability", [&](auto& b) { const float v = -0.125f; std::memcpy(b.data() + maps_at, &v, 4); },
       "map entry not finite and >= 0", true},
      {"map sums to 1.5", [&](auto& b) { const float v = 0.625f; std::memcpy(b.data() + maps_at, &v, 4); },
       "map does not sum to 1", true},
      {"oversized", [](auto& b) { b.resize(max_report_bytes + 1); }, "oversized"},
      // Finite, but no place: squared in the fusion, 1e308 overflows and poisons a track.
      {"mean 1e308", [](auto& b) { put_f64(b, first_mean_at, 1e308); }, "mean beyond 1e7 m"},
      {"variance 1e20", [](auto& b) { put_f64(b, first_cov_at, 1e20); }, "variance beyond (1e7 m)^2"},
  };
  ASSERT_GE(kinds.size(), 20u);
  for (const auto& k : kinds) {
    auto b = k.with_maps ? good_maps : good;
    k.damage(b);
    const auto got = decode_report(b);
    EXPECT_FALSE(got.report) << k.what;
    EXPECT_EQ(got.reject_reason, k.reason) << k.what;
  }
}

// Random damage never crashes the decoder and never lets an invalid report through.
TEST(report_message, survives_random_damage) {
  const auto good = encode_report(sample(true));
  std::uint64_t s = 1;
  for (int trial = 0; trial < 20000; ++trial) {
    auto b = good;
    for (int k = 0; k < 3; ++k) {
      s = s * 6364136223846793005ull + 1442695040888963407ull;
      b[(s >> 33) % b.size()] ^= static_cast<std::uint8_t>(s >> 17);
    }
    if (trial % 7 == 0) b.resize((s >> 40) % b.size());
    const auto got = decode_report(b);
    if (got.report) EXPECT_NO_THROW(encode_report(*got.report));  // accepted => valid
    else EXPECT_FALSE(got.reject_reason.empty());
  }
}

TEST(report_message, topics_name_the_site_ap_and_device_and_must_match_the_payload) {
  EXPECT_EQ(report_topic("lab-7", "AP1", "02:00:00:00:00:01"), "csipos/v1/lab-7/reports/AP1/02:00:00:00:00:01");
  const auto parts = parse_report_topic("csipos/v1/lab-7/reports/AP1/dev");
  ASSERT_TRUE(parts);
  EXPECT_EQ(parts->site, "lab-7");
  EXPECT_EQ(parts->ap, "AP1");
  EXPECT_EQ(parts->device, "dev");
  for (const char* bad : {"csipos/v2/lab/reports/AP1/dev", "csipos/v1/lab/positions/dev", "csipos/v1/lab/reports/AP1/dev/x",
                          "csipos/v1//reports/AP1/dev", "csipos/v1/lab/reports/AP1/"}) {
    EXPECT_FALSE(parse_report_topic(bad)) << bad;
  }
  const auto b = encode_report(sample());
  EXPECT_TRUE(decode_report_on_topic("csipos/v1/lab-7/reports/AP1/02:00:00:00:00:01", b).report);
  EXPECT_EQ(decode_report_on_topic("csipos/v1/lab-8/reports/AP1/02:00:00:00:00:01", b).reject_reason, "site differs from the topic's");
  EXPECT_EQ(decode_report_on_topic("csipos/v1/lab-7/reports/AP2/02:00:00:00:00:01", b).reject_reason, "AP differs from the topic's");
  EXPECT_EQ(decode_report_on_topic("csipos/v1/lab-7/reports/AP1/other", b).reject_reason, "device differs from the topic's");
  EXPECT_EQ(decode_report_on_topic("csipos/v1/lab-7/AP1", b).reject_reason, "not a report topic");
  EXPECT_THAT([] { report_topic("lab", "AP+1", "dev"); }, testing::ThrowsMessage<error>(HasSubstr("AP name 'AP+1'")));
}

}  // namespace
// Partitions: a fixed function of the name (FNV-1a 64, stated here so other implementations can
// match it), every device in exactly one, and roughly even over many devices.
TEST(report_message, devices_split_evenly_into_partitions) {
  EXPECT_EQ(device_partition("", 1000), 14695981039346656037ull % 1000);
  EXPECT_EQ(device_partition("a", 1u << 31), 0xaf63dc4c8601ec8cull % (1u << 31));
  EXPECT_EQ(device_partition("anything", 1), 0u);
  std::vector<int> counts(4, 0);
  for (int d = 0; d < 4000; ++d) ++counts[device_partition(fmt::format("0200000{:05x}", d), 4)];
  for (const int c : counts) EXPECT_NEAR(c, 1000, 120);
}

}  // namespace csipos::live
