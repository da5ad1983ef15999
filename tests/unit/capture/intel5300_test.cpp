// SPDX-License-Identifier: MIT
#include "csipos/core/error.h"
#include "csipos/io/text_file.h"
#include "csipos/capture/intel5300.h"
#include "csipos/core/rng.h"
#include "unit/io/golden_support.h"
#include "intel5300_writer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fmt/format.h>

namespace csipos::capture {
namespace testing_support = io::testing_support;
namespace {

using testing_support::append_intel5300_record;
using testing_support::bfee_record;
using testing_support::fixtures_dir;

// A record with CSI values drawn from `r` (int8, both signs and the extremes).
bfee_record random_record(rng& r, std::uint8_t num_rx, std::uint8_t num_tx, std::uint32_t timestamp_us) {
  bfee_record b;
  b.num_rx = num_rx;
  b.num_tx = num_tx;
  b.timestamp_low = timestamp_us;
  b.raw_csi.resize(2u * 30u * num_rx * num_tx);
  for (auto& v : b.raw_csi) v = static_cast<std::int8_t>(static_cast<std::uint8_t>(r() & 0xff));
  return b;
}

// A file of `n` 3 x 2 records 10 ms apart.
std::vector<std::uint8_t> constructed_file(std::size_t n) {
  rng r(5);
  std::vector<std::uint8_t> bytes;
  for (std::size_t i = 0; i < n; ++i) {
    auto b = random_record(r, 3, 2, static_cast<std::uint32_t>(1'000'000 + 10'000 * i));
    b.bfee_count = static_cast<std::uint16_t>(i);
    append_intel5300_record(bytes, b);
  }
  return bytes;
}

TEST(intel5300_fixture, every_record_matches_the_reference_parser) {
  CSIPOS_REQUIRE_FIXTURES();
  const auto bytes = io::read_file_bytes(fixtures_dir / "intel5300/example.dat");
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

// A real log that mixes 1, 2 and 3 TX antennas (29 frames), against CSIKit's decoding: every
// frame's raw CSI is CSIKit's, in its (subcarrier group, RX, TX) order.
TEST(intel5300_fixture, a_log_of_mixed_tx_counts_decodes_exactly_frame_by_frame) {
  CSIPOS_REQUIRE_FIXTURES();
  const auto parsed = parse_intel5300(io::read_file_bytes(fixtures_dir / "intel5300/log.all_csi.6.7.6.dat"));
  const auto ref_file = fixtures_dir / "intel5300/log.all_csi.6.7.6.csikit.h5";
  ASSERT_EQ(parsed.records.size(), 29u);
  std::size_t frames = 0;
  for (const auto& group : testing_support::golden_groups(ref_file)) {
    if (group.rfind("shape_", 0) != 0) continue;
    const auto csi = testing_support::read_golden_complex(ref_file, group + "/csi");
    const auto index = testing_support::read_golden_real(ref_file, group + "/frame_index");
    const std::size_t g_count = csi.dims[1], mr = csi.dims[2], mt = csi.dims[3];
    for (std::size_t j = 0; j < index.size(); ++j) {
      const auto& r = parsed.records[static_cast<std::size_t>(index[j])];
      ASSERT_EQ(static_cast<std::size_t>(r.num_rx), mr);
      ASSERT_EQ(static_cast<std::size_t>(r.num_tx), mt);
      for (std::size_t g = 0; g < g_count; ++g) {
        for (std::size_t rx = 0; rx < mr; ++rx) {
          for (std::size_t tx = 0; tx < mt; ++tx) {
            ASSERT_EQ(std::complex<double>(r.csi[(tx * mr + rx) * 30 + g]), csi.values[((j * g_count + g) * mr + rx) * mt + tx])
                << group << " frame " << j << " group " << g << " rx " << rx << " tx " << tx;
          }
        }
      }
      ++frames;
    }
  }
  EXPECT_EQ(frames, 29u);
}

// Its import keeps one shape - 10 frames of 3 x 1 and 10 of 3 x 3: the one with more values
// per row - and counts the others by shape; --select-antennas picks another.
TEST(intel5300_fixture, a_log_of_mixed_tx_counts_keeps_one_shape_and_counts_the_others) {
  CSIPOS_REQUIRE_FIXTURES();
  const auto path = fixtures_dir / "intel5300/log.all_csi.6.7.6.dat";
  const auto c = import_intel5300(path, {});
  EXPECT_EQ(c.num_rows(), 10u);
  EXPECT_EQ(c.num_tx, 3);
  EXPECT_EQ(c.report.dropped.at("another shape: 3 x 1 antennas, W = 64 (30 trained tones)"), 10u);
  EXPECT_EQ(c.report.dropped.at("another shape: 3 x 2 antennas, W = 64 (30 trained tones)"), 9u);
  intel5300_import_options o;
  o.shape.num_tx = 2;
  const auto two = import_intel5300(path, o);
  EXPECT_EQ(two.num_rows(), 9u);
  EXPECT_EQ(two.num_tx, 2);
  o.shape.num_tx = 4;  // none: nothing kept, every frame counted under its shape
  const auto none = import_intel5300(path, o);
  EXPECT_EQ(none.num_rows(), 0u);
  EXPECT_EQ(none.report.num_dropped(), 29u);
  EXPECT_EQ(none.report.dropped.at("another shape: 3 x 3 antennas, W = 64 (30 trained tones)"), 10u);
}

TEST(intel5300_import, fixture_becomes_rows_on_the_grouped_tones) {
  CSIPOS_REQUIRE_FIXTURES();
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
  const auto parsed = parse_intel5300(io::read_file_bytes(fixtures_dir / "intel5300/example.dat"));
  const auto scaled = intel5300_scaled_csi(parsed.records[0]);
  const cf32 expected(scaled[(0 * 3 + 1) * 30 + 0]);
  EXPECT_EQ(c.csi[(4 * 3 + 1) * 2 + 0], expected);
}

TEST(intel5300_import, cut_and_corrupt_files_are_counted_not_fatal) {
  const auto bytes = constructed_file(26);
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

// ---- constructed captures: the writer's bytes back through the parser ------------------

TEST(intel5300_parse, constructed_records_round_trip_bit_for_bit_with_the_rx_permutation) {
  rng r(3);
  for (const auto& [nrx, ntx] : {std::pair<std::uint8_t, std::uint8_t>{1, 1}, {2, 1}, {3, 2}, {3, 3}, {1, 3}}) {
    auto b = random_record(r, nrx, ntx, 77);
    // Raw RX j is antenna perm[j]: (2, 0, 1) for three antennas, (1, 0) for two.
    const std::array<int, 3> perm = nrx == 3 ? std::array<int, 3>{2, 0, 1} : nrx == 2 ? std::array<int, 3>{1, 0, 2} : std::array<int, 3>{0, 1, 2};
    b.antenna_sel = static_cast<std::uint8_t>(perm[0] | (perm[1] << 2) | (perm[2] << 4));
    b.rate = 0x4900;  // 40 MHz flag
    std::vector<std::uint8_t> bytes;
    append_intel5300_record(bytes, b);
    const auto parsed = parse_intel5300(bytes);
    ASSERT_EQ(parsed.records.size(), 1u) << parsed.report.summary();
    const auto& got = parsed.records[0];
    EXPECT_EQ(got.num_rx, nrx);
    EXPECT_EQ(got.num_tx, ntx);
    EXPECT_EQ(got.timestamp_low, 77u);
    EXPECT_EQ(got.noise, -92);
    EXPECT_TRUE(got.ht40());
    const std::size_t pairs = static_cast<std::size_t>(nrx) * ntx;
    for (std::size_t g = 0; g < 30; ++g) {
      for (std::size_t j = 0; j < pairs; ++j) {
        const std::size_t rx = j / ntx, tx = j % ntx;
        const auto at = (tx * nrx + static_cast<std::size_t>(perm[rx])) * 30 + g;
        const cf32 want(b.raw_csi[2 * (g * pairs + j)], b.raw_csi[2 * (g * pairs + j) + 1]);
        ASSERT_EQ(got.csi[at], want) << int(nrx) << "x" << int(ntx) << " group " << g << " pair " << j;
      }
    }
  }
}

TEST(intel5300_parse, a_selection_that_is_not_a_permutation_leaves_the_rx_order) {
  rng r(4);
  auto b = random_record(r, 3, 1, 0);
  b.antenna_sel = 0b000000;  // (0, 0, 0): read_bf_file.m warns and keeps the order
  std::vector<std::uint8_t> bytes;
  append_intel5300_record(bytes, b);
  const auto got = parse_intel5300(bytes).records.at(0);
  for (std::size_t rx = 0; rx < 3; ++rx) EXPECT_EQ(got.csi[rx * 30], cf32(b.raw_csi[2 * rx], b.raw_csi[2 * rx + 1]));
}

TEST(intel5300_import, constructed_file_becomes_rows_and_the_clock_unwraps) {
  rng r(6);
  std::vector<std::uint8_t> bytes;
  // The 32-bit microsecond clock wraps between the second and third record.
  for (const std::uint32_t t : {0xFFFF'F000u, 0xFFFF'FC18u, 0x0000'0400u}) append_intel5300_record(bytes, random_record(r, 3, 2, t));
  std::vector<std::uint8_t> other_kind = {0x00, 0x03, 0xc1, 0x01, 0x02};  // a non-beamforming record
  bytes.insert(bytes.begin(), other_kind.begin(), other_kind.end());
  const auto c = import_intel5300_bytes(bytes, {});
  ASSERT_EQ(c.num_rows(), 3u);
  EXPECT_EQ(c.report.dropped.at("not a beamforming record"), 1u);
  EXPECT_NEAR(c.time_s[1] - c.time_s[0], 3096e-6, 1e-9);  // 0xFFFFFC18 - 0xFFFFF000
  EXPECT_NEAR(c.time_s[2] - c.time_s[1], 2024e-6, 1e-9);  // 0x400 + 2^32 - 0xFFFFFC18
  // Raw mode keeps the int8 values; group g sits on its tone, (rx, tx) fastest-tx.
  intel5300_import_options raw;
  raw.raw = true;
  const auto rows = import_intel5300_bytes(bytes, raw);
  const auto parsed = parse_intel5300(bytes);
  const auto subs = intel5300_subcarriers(false);
  for (std::size_t g = 0; g < 30; ++g) {
    const auto tone = static_cast<std::size_t>(subcarrier_index(subs[g], 64));
    EXPECT_EQ(rows.csi[(tone * 3 + 2) * 2 + 1], parsed.records[0].csi[(1 * 3 + 2) * 30 + g]) << g;
  }
}

}  // namespace
}  // namespace csipos::capture
