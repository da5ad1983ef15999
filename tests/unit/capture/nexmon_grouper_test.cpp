// SPDX-License-Identifier: MIT
#include "csipos/core/error.h"
#include "csipos/core/rng.h"
#include "csipos/capture/nexmon_encode.h"
#include "csipos/capture/nexmon_grouper.h"
#include "csipos/capture/nexmon_import.h"
#include "csipos/capture/pcap_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

namespace csipos::capture {
namespace {

struct frame {
  double time_s;
  std::vector<std::uint8_t> payload;
};

// Two transmitters' 2 x 2 packets, interleaved, one packet of the first missing a pair.
std::vector<frame> campaign() {
  const nexmon_options o{.chip = nexmon_chip::bcm4366c0};
  rng r(4);
  std::vector<frame> out;
  for (int packet = 0; packet < 6; ++packet) {
    for (int mac = 0; mac < 2; ++mac) {
      for (int pair = 0; pair < 4; ++pair) {
        if (mac == 0 && packet == 2 && pair == 3) continue;  // lost
        nexmon_header h;
        h.source_mac = {2, 0, 0, 0, 0, static_cast<std::uint8_t>(mac)};
        h.sequence = static_cast<std::uint16_t>(100 + packet);
        h.core = pair / 2, h.stream = pair % 2;
        h.chanspec = nexmon_chanspec(42, 80e6);
        std::vector<cf32> csi(256);
        for (auto& x : csi) x = cf32(static_cast<float>(100 * r.normal()), static_cast<float>(100 * r.normal()));
        out.push_back({1000.0 + 0.01 * packet + 0.001 * mac, encode_nexmon_payload(h, csi, o)});
      }
    }
  }
  return out;
}

// Frame by frame, the grouper hands on the rows the importer finds in the capture, the same.
TEST(nexmon_grouper, hands_on_the_rows_the_importer_finds) {
  const auto frames = campaign();
  pcap_writer pcap;
  for (const auto& f : frames) pcap.add(f.time_s, nexmon_udp_frame(f.payload));
  nexmon_import_options io;
  io.decode.chip = nexmon_chip::bcm4366c0;
  io.phy_status_words = false;
  const auto c = import_nexmon_bytes(pcap.bytes(), io);
  ASSERT_EQ(c.report.rows_kept, 11u);  // 12 packets, one incomplete

  nexmon_grouper g(c.numerology, 2, 2, io.decode);
  std::vector<nexmon_row> rows;
  for (const auto& f : frames) {
    if (auto row = g.add(f.payload, f.time_s)) rows.push_back(std::move(*row));
  }
  g.expire(2000.0, 1.0);
  ASSERT_EQ(rows.size(), 11u);
  EXPECT_EQ(g.report().rows_kept, 11u);
  EXPECT_EQ(g.report().dropped.size(), 1u);
  EXPECT_EQ(g.report().dropped.begin()->second, 1u);
  EXPECT_THAT(g.report().dropped.begin()->first, testing::MatchesRegex("incomplete \\(core, stream\\) group \\([1-3] of 2 x 2 pairs\\)"));
  const std::size_t row_size = 256 * 4;
  for (const auto& row : rows) {
    // The importer's row with the same first-frame time.
    std::size_t k = 0;
    while (k < c.time_s.size() && std::abs(c.time_s[k] - row.time_s) > 1e-6) ++k;  // pcap keeps microseconds
    ASSERT_LT(k, c.time_s.size()) << row.time_s;
    ASSERT_EQ(row.csi.size(), row_size);
    for (std::size_t i = 0; i < row_size; ++i) ASSERT_EQ(row.csi[i], c.csi[k * row_size + i]) << k << " " << i;
  }
}

TEST(nexmon_grouper, counts_what_it_cannot_use_and_expires_stale_packets) {
  const auto n = vht_numerology(80e6, 5.21e9);
  nexmon_grouper g(n, 1, 1, {.chip = nexmon_chip::bcm4366c0});
  const std::vector<std::uint8_t> junk{1, 2, 3};
  EXPECT_FALSE(g.add(junk, 0.0));
  nexmon_header h;
  h.chanspec = nexmon_chanspec(6, 20e6);  // 64 tones against the grid's 256
  EXPECT_FALSE(g.add(encode_nexmon_payload(h, std::vector<cf32>(64), {}), 0.0));
  h.chanspec = nexmon_chanspec(42, 80e6);
  h.core = 1;  // beyond 1 x 1
  EXPECT_FALSE(g.add(encode_nexmon_payload(h, std::vector<cf32>(256), {}), 0.0));
  EXPECT_EQ(g.report().packets_read, 3u);
  EXPECT_EQ(g.report().dropped.at("no Nexmon magic"), 1u);
  EXPECT_EQ(g.report().dropped.at("other bandwidth"), 1u);
  EXPECT_EQ(g.report().dropped.at("core or stream beyond the 1 x 1 (core, stream) pairs expected"), 1u);
  nexmon_grouper two(n, 2, 1, {.chip = nexmon_chip::bcm4366c0});
  h.core = 0;
  EXPECT_FALSE(two.add(encode_nexmon_payload(h, std::vector<cf32>(256), {}), 5.0));  // waits for core 1
  two.expire(5.5, 1.0);
  EXPECT_TRUE(two.report().dropped.empty());
  two.expire(6.5, 1.0);
  EXPECT_EQ(two.report().dropped.at("incomplete (core, stream) group (1 of 2 x 1 pairs)"), 1u);
}

// encode_nexmon_row is the grouper's inverse: a row of values the chip can represent (decoded
// from random words) comes back bit for bit, untrained tones zero; others to the chip's rounding.
TEST(nexmon_grouper, takes_back_the_row_encode_nexmon_row_wrote) {
  const auto n = vht_numerology(80e6, 5.21e9);
  const int mr = 3, mt = 2;
  const std::size_t w = 256;
  rng r(11);
  std::vector<cf32> row(w * mr * mt);
  for (auto& x : row) x = decode_nexmon_float_4366c0(static_cast<std::uint32_t>(r()));
  std::vector<std::uint8_t> trained(w, 0);
  for (const int i : n.used_subcarriers) trained[static_cast<std::size_t>(i)] = 1;
  nexmon_header h;
  h.source_mac = {2, 0, 0, 0, 0, 9};
  h.sequence = 4095;
  h.chanspec = nexmon_chanspec(42, 80e6);
  const nexmon_options o{.chip = nexmon_chip::bcm4366c0};
  const auto payloads = encode_nexmon_row(row, mr, mt, h, o);
  ASSERT_EQ(payloads.size(), static_cast<std::size_t>(mr * mt));
  nexmon_grouper g(n, mr, mt, o);
  std::optional<nexmon_row> got;
  for (std::size_t k = 0; k < payloads.size(); ++k) {
    got = g.add(payloads[k], 5.0);
    ASSERT_EQ(got.has_value(), k + 1 == payloads.size()) << k;
  }
  EXPECT_EQ(got->sequence, 4095);
  EXPECT_EQ(got->source_mac, h.source_mac);
  for (std::size_t i = 0; i < w; ++i) {
    for (std::size_t s = 0; s < static_cast<std::size_t>(mr * mt); ++s) {
      const std::size_t k = i * mr * mt + s;
      ASSERT_EQ(got->csi[k], trained[i] ? row[k] : cf32{}) << i << " " << s;
    }
  }
  EXPECT_THROW(encode_nexmon_row(std::span<const cf32>(row).first(w * mr * mt - 1), mr, mt, h, o), error);
}

}  // namespace
}  // namespace csipos::capture
