// SPDX-License-Identifier: MIT
#include "csipos/core/error.h"
#include "csipos/io/intel5300.h"
#include "golden_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fmt/format.h>

namespace csipos::io {
namespace {

using testing_support::fixtures_dir;

TEST(intel5300_fixture, every_record_matches_the_reference_parser) {
  const auto bytes = read_file_bytes(fixtures_dir / "intel5300/example.dat");
  const auto parsed = parse_intel5300(bytes);
  const auto golden_file = fixtures_dir / "intel5300/example.golden.h5";
  const auto frames = testing_support::golden_groups(golden_file);
  ASSERT_EQ(frames.size(), 26u);
  ASSERT_EQ(parsed.records.size(), frames.size());
  EXPECT_EQ(parsed.report.dropped.size(), 0u);
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const auto& r = parsed.records[f];
    const auto field = [&](const char* name) {
      return testing_support::read_golden_real(golden_file, "/" + frames[f] + "/" + name);
    };
    EXPECT_EQ(r.timestamp_low, field("timestamp_low")[0]);
    EXPECT_EQ(r.bfee_count, field("bfee_count")[0]);
    EXPECT_EQ(r.num_rx, field("Nrx")[0]);
    EXPECT_EQ(r.num_tx, field("Ntx")[0]);
    EXPECT_EQ(r.rssi_a, field("rssi_a")[0]);
    EXPECT_EQ(r.rssi_b, field("rssi_b")[0]);
    EXPECT_EQ(r.rssi_c, field("rssi_c")[0]);
    EXPECT_EQ(r.noise, field("noise")[0]);
    EXPECT_EQ(r.agc, field("agc")[0]);
    EXPECT_EQ(r.rate, field("rate")[0]);
    const auto perm = field("perm");
    for (int j = 0; j < r.num_rx; ++j) EXPECT_EQ(r.perm[static_cast<std::size_t>(j)] + 1, perm[static_cast<std::size_t>(j)]);
    const auto csi = testing_support::read_golden_complex(golden_file, "/" + frames[f] + "/csi");
    ASSERT_EQ(csi.values.size(), r.csi.size());
    for (std::size_t i = 0; i < csi.values.size(); ++i) EXPECT_EQ(std::complex<double>(r.csi[i]), csi.values[i]) << f << " " << i;
    const auto scaled = testing_support::read_golden_complex(golden_file, "/" + frames[f] + "/csi_scaled");
    const auto mine = intel5300_scaled_csi(r);
    for (std::size_t i = 0; i < mine.size(); ++i) {
      EXPECT_NEAR(std::abs(mine[i] - scaled.values[i]), 0.0, 1e-9 * (1 + std::abs(scaled.values[i]))) << f << " " << i;
    }
  }
}

TEST(intel5300_import, fixture_becomes_rows_on_the_grouped_tones) {
  const auto c = import_intel5300(fixtures_dir / "intel5300/example.dat", {});
  ASSERT_EQ(c.num_rows(), 26u);
  EXPECT_EQ(c.num_rx, 3);
  EXPECT_EQ(c.num_tx, 2);
  EXPECT_EQ(c.numerology.num_subcarriers, 64);
  EXPECT_EQ(c.numerology.used_subcarriers.size(), 30u);
  EXPECT_EQ(c.numerology.used_subcarriers.front(), 32 - 28);
  EXPECT_EQ(c.numerology.used_subcarriers[14], 32 - 1);
  for (std::size_t i = 1; i < c.num_rows(); ++i) EXPECT_GT(c.time_s[i], c.time_s[i - 1]);
  // Row 0, group 0 (subcarrier -28, index 4), RX 1, TX 0 equals the scaled reference [0, 1, 0].
  const auto parsed = parse_intel5300(read_file_bytes(fixtures_dir / "intel5300/example.dat"));
  const auto scaled = intel5300_scaled_csi(parsed.records[0]);
  const cf32 expected(scaled[(0 * 3 + 1) * 30 + 0]);
  EXPECT_EQ(c.csi[(4 * 3 + 1) * 2 + 0], expected);
}

TEST(intel5300_import, cut_and_corrupt_files_are_counted_not_fatal) {
  const auto bytes = read_file_bytes(fixtures_dir / "intel5300/example.dat");
  const std::vector<std::uint8_t> cut(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(bytes.size() / 2 + 100));  // mid-record
  const auto half = parse_intel5300(cut);
  EXPECT_GT(half.records.size(), 5u);
  EXPECT_LT(half.records.size(), 26u);
  EXPECT_EQ(half.report.dropped.at("truncated record at the end of the file"), 1u);
  // A record claiming 4 x 4 antennas.
  auto bad = bytes;
  bad[3 + 8] = 4;
  const auto b = parse_intel5300(bad);
  EXPECT_EQ(b.records.size(), 25u);
  EXPECT_EQ(b.report.dropped.at("antenna counts outside 1..3"), 1u);
  // Garbage is not a crash.
  std::vector<std::uint8_t> noise(5000);
  for (std::size_t i = 0; i < noise.size(); ++i) noise[i] = static_cast<std::uint8_t>((i * 2654435761u) >> 13);
  const auto n = parse_intel5300(noise);
  EXPECT_GT(n.report.packets_read, 0u);
  EXPECT_THROW(import_intel5300("/nonexistent.dat", {}), error);
}

}  // namespace
}  // namespace csipos::io
