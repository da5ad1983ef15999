// SPDX-License-Identifier: MIT
// FeitCSI records: constructed files (the layout of feitcsi.kuskosoft.com/csi_format) and the
// real AX210 captures of the fixtures against CSIKit's decoding.
#include "csipos/capture/feitcsi.h"
#include "csipos/capture/record_stream.h"
#include "csipos/core/error.h"
#include "csipos/io/text_file.h"
#include "unit/io/golden_support.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>

namespace csipos::capture {
namespace {

using io::testing_support::fixtures_dir;

struct constructed_record {
  std::uint32_t ftm_clock = 0;
  std::uint8_t num_rx = 2, num_tx = 1;
  std::uint32_t tones = 56;
  std::uint32_t rate_flags = (2u << 8) | (0u << 11) | 7u;  // HT, 20 MHz, MCS 7
  std::array<std::uint8_t, 6> mac{0x00, 0x07, 0x0e, 0x7c, 0xe8, 0x30};
};

// One record as FeitCSI writes it: value (rx, tx, k) = (1000 rx + 100 tx + k, -k).
void append(std::vector<std::uint8_t>& out, const constructed_record& r) {
  std::vector<std::uint8_t> h(272, 0);
  const auto put32 = [&](std::size_t at, std::uint32_t v) { std::memcpy(h.data() + at, &v, 4); };
  const std::uint32_t size = 4 * r.tones * r.num_rx * r.num_tx;
  put32(0, size);
  put32(8, r.ftm_clock);
  h[46] = r.num_rx;
  h[47] = r.num_tx;
  put32(52, r.tones);
  put32(60, 67);
  put32(64, 68);
  std::memcpy(h.data() + 68, r.mac.data(), 6);
  put32(92, r.rate_flags);
  out.insert(out.end(), h.begin(), h.end());
  for (int rx = 0; rx < r.num_rx; ++rx) {
    for (int tx = 0; tx < r.num_tx; ++tx) {
      for (int k = 0; k < static_cast<int>(r.tones); ++k) {
        const auto re = static_cast<std::int16_t>(1000 * rx + 100 * tx + k), im = static_cast<std::int16_t>(-k);
        out.insert(out.end(), reinterpret_cast<const std::uint8_t*>(&re), reinterpret_cast<const std::uint8_t*>(&re) + 2);
        out.insert(out.end(), reinterpret_cast<const std::uint8_t*>(&im), reinterpret_cast<const std::uint8_t*>(&im) + 2);
      }
    }
  }
}

// The pilots as FeitCSI's own tables index the reported tones (include/Csi.h there).
TEST(mvm_tones, pilots_sit_where_feitcsi_indexes_them) {
  const struct {
    mvm_format format;
    int width, tones;
    std::vector<std::size_t> pilot_indices;
  } plans[] = {
      {mvm_format::legacy_ofdm, 20, 52, {5, 19, 32, 46}},
      {mvm_format::ht, 20, 56, {7, 21, 34, 48}},
      {mvm_format::vht, 40, 114, {5, 33, 47, 66, 80, 108}},
      {mvm_format::vht, 80, 242, {19, 47, 83, 111, 130, 158, 194, 222}},
      {mvm_format::vht, 160, 484, {19, 47, 83, 111, 130, 158, 194, 222, 261, 289, 325, 353, 372, 400, 436, 464}},
      {mvm_format::he, 20, 242, {6, 32, 74, 100, 141, 167, 209, 235}},
      {mvm_format::he, 40, 484, {6, 32, 74, 100, 140, 166, 208, 234, 249, 275, 317, 343, 383, 409, 451, 477}},
      {mvm_format::he, 80, 996, {32, 100, 166, 234, 274, 342, 408, 476, 519, 587, 653, 721, 761, 829, 895, 963}},
      {mvm_format::he, 160, 1992, {32, 100, 166, 234, 274, 342, 408, 476, 519, 587, 653, 721, 761, 829, 895, 963, 1028,
                                       1096, 1162, 1230, 1270, 1338, 1404, 1472, 1515, 1583, 1649, 1717, 1757, 1825, 1891, 1959}},
  };
  for (const auto& p : plans) {
    const auto plan = mvm_tones(p.format, p.width, p.tones, 5.5e9);
    ASSERT_TRUE(plan) << to_string(p.format) << p.width;
    ASSERT_EQ(plan->reported.size(), static_cast<std::size_t>(p.tones));
    std::vector<std::size_t> at;
    for (std::size_t k = 0; k < plan->reported.size(); ++k) {
      if (std::binary_search(plan->pilots.begin(), plan->pilots.end(), plan->reported[k])) at.push_back(k);
    }
    EXPECT_EQ(at, p.pilot_indices) << to_string(p.format) << " " << p.width;
    EXPECT_EQ(plan->numerology.used_subcarriers.size(), p.tones - p.pilot_indices.size());
    EXPECT_NO_THROW(validate(plan->numerology));
  }
  EXPECT_FALSE(mvm_tones(mvm_format::ht, 20, 52, 5.5e9));  // a count the format does not have
  EXPECT_FALSE(mvm_tones(mvm_format::eht, 320, 3984, 5.5e9));
}

TEST(feitcsi_parse, constructed_records_come_back_field_by_field) {
  std::vector<std::uint8_t> file;
  constructed_record a;
  a.ftm_clock = 4294967000u;  // wraps before the next
  append(file, a);
  constructed_record b = a;
  b.ftm_clock = 2904;  // 3200 ticks later = 10 us
  b.num_tx = 2;
  append(file, b);
  const auto p = parse_feitcsi(file);
  ASSERT_EQ(p.records.size(), 2u);
  EXPECT_EQ(p.report.num_dropped(), 0u);
  const auto& r = p.records[1];
  EXPECT_EQ(r.num_rx, 2);
  EXPECT_EQ(r.num_tx, 2);
  EXPECT_EQ(r.num_subcarriers, 56);
  EXPECT_EQ(r.format(), mvm_format::ht);
  EXPECT_EQ(r.width_mhz(), 20);
  EXPECT_EQ(r.mcs(), 7);
  EXPECT_EQ(r.rssi_1, 67u);
  EXPECT_EQ(r.source_mac, a.mac);
  EXPECT_EQ(r.csi[(1 * 2 + 1) * 56 + 5], cf32(1105, -5));  // [rx 1, tx 1, tone 5]
  // Cut mid-record: the complete one is kept; a header whose sizes disagree ends the parse.
  auto cut = file;
  cut.resize(cut.size() - 10);
  const auto q = parse_feitcsi(cut);
  EXPECT_EQ(q.records.size(), 1u);
  EXPECT_EQ(q.report.dropped.at("truncated record at the end of the file"), 1u);
  auto bad = file;
  bad[0] ^= 4;
  EXPECT_EQ(parse_feitcsi(bad).report.dropped.at("damaged header (sizes disagree); the rest of the file is unread"), 1u);
}

TEST(feitcsi_import, rows_on_the_format_grid_pilots_untrained_one_shape_kept) {
  std::vector<std::uint8_t> file;
  constructed_record r;
  for (std::uint32_t i = 0; i < 3; ++i) {
    r.ftm_clock = 1000 + 3200 * i;
    append(file, r);
  }
  constructed_record legacy = r;  // a 52-tone legacy frame between them
  legacy.tones = 52;
  legacy.rate_flags = 1u << 8;
  append(file, legacy);
  constructed_record unknown = r;
  unknown.rate_flags = (4u << 8) | (4u << 11);  // HE 320 MHz
  append(file, unknown);
  const auto c = import_feitcsi_bytes(file, {});
  ASSERT_EQ(c.num_rows(), 3u);
  EXPECT_EQ(c.numerology.num_subcarriers, 64);
  EXPECT_EQ(c.numerology.used_subcarriers.size(), 52u);  // 56 less the 4 pilots
  EXPECT_EQ(c.num_rx, 2);
  EXPECT_NEAR(c.time_s[2] - c.time_s[0], 20e-6, 1e-12);
  EXPECT_DOUBLE_EQ(c.time_s[0], 1000 / 320e6);  // the clock's own reading: files in sequence line up
  // Tone k = 0 is subcarrier -28 (index 4); k = 7 is the pilot -21: untrained, 0.
  EXPECT_EQ(c.csi[(4 * 2 + 1) * 1 + 0], cf32(1000, 0));
  EXPECT_EQ(c.csi[(11 * 2 + 0) * 1 + 0], cf32{});
  EXPECT_EQ(c.report.dropped.at("another shape: 2 x 1 antennas, W = 64 (48 trained tones)"), 1u);
  EXPECT_EQ(c.report.dropped.at("HE 320 MHz with 56 tones (not a tone plan csipos knows)"), 1u);
  feitcsi_import_options o;
  o.shape.num_tones = 48;
  EXPECT_EQ(import_feitcsi_bytes(file, o).num_rows(), 1u);
  o = {};
  o.source_mac = std::array<std::uint8_t, 6>{1, 2, 3, 4, 5, 6};
  EXPECT_EQ(import_feitcsi_bytes(file, o).report.dropped.at("other source MAC"), 4u);  // the four of known tone plans
}

// --mac picks the station first, the shape among its frames: more frames of another station in
// another format do not make the import keep theirs.
TEST(feitcsi_import, the_shape_is_chosen_among_the_frames_of_the_selected_station) {
  std::vector<std::uint8_t> file;
  constructed_record mine;  // HT 56 tones
  constructed_record other = mine;
  other.tones = 52;
  other.rate_flags = 1u << 8;  // legacy
  other.mac = {2, 2, 2, 2, 2, 2};
  for (int i = 0; i < 5; ++i) append(file, other);
  for (int i = 0; i < 2; ++i) append(file, mine);
  feitcsi_import_options o;
  o.source_mac = mine.mac;
  const auto c = import_feitcsi_bytes(file, o);
  EXPECT_EQ(c.num_rows(), 2u);
  EXPECT_EQ(c.report.dropped.at("other source MAC"), 5u);
  EXPECT_EQ(import_feitcsi_bytes(file, {}).num_rows(), 5u);  // without it, the most frames win
}

// Every real AX210 capture: every tone of every frame equals CSIKit's decoding, except the
// pilots, which the firmware reports as 0 and CSIKit interpolates; CSIKit's time stamps are the
// FTM clock's 320 MHz ticks.
TEST(feitcsi_fixture, every_frame_equals_the_reference_but_the_pilots) {
  CSIPOS_REQUIRE_FIXTURES();
  const char* files[] = {"HT20_2452", "HT40_2452", "VHT20_5500", "VHT40_5500", "VHT80_5500", "VHT160_5500",
                         "HESU20_5500", "HESU40_5500", "HESU80_5500", "HESU160_5500"};
  for (const char* name : files) {
    SCOPED_TRACE(name);
    const auto path = fixtures_dir / "feitcsi" / (std::string(name) + ".csi");
    const auto ref_file = fixtures_dir / "feitcsi" / (std::string(name) + ".csikit.h5");
    const auto parsed = parse_feitcsi(io::read_file_bytes(path));
    const auto ref = io::testing_support::read_golden_complex(ref_file, "shape_0/csi");
    const auto times = io::testing_support::read_golden_real(ref_file, "timestamps");
    ASSERT_EQ(parsed.records.size(), ref.dims[0]);
    EXPECT_EQ(parsed.report.num_dropped(), 0u);
    const std::size_t k_count = ref.dims[1], mr = ref.dims[2], mt = ref.dims[3];
    const auto& r0 = parsed.records[0];
    const auto plan = mvm_tones(r0.format(), r0.width_mhz(), r0.num_subcarriers, 5.5e9);
    ASSERT_TRUE(plan);
    std::size_t pilots = 0, equal = 0;
    for (std::size_t f = 0; f < parsed.records.size(); ++f) {
      const auto& r = parsed.records[f];
      EXPECT_NEAR(static_cast<double>(static_cast<std::uint32_t>(r.ftm_clock - r0.ftm_clock)) / 320e6, times[f], 1e-9);
      for (std::size_t k = 0; k < k_count; ++k) {
        const bool pilot = std::binary_search(plan->pilots.begin(), plan->pilots.end(), plan->reported[k]);
        for (std::size_t rx = 0; rx < mr; ++rx) {
          for (std::size_t tx = 0; tx < mt; ++tx) {
            const auto got = r.csi[(rx * mt + tx) * k_count + k];
            if (pilot) {
              ASSERT_EQ(got, cf32{}) << "frame " << f << " tone " << k;
              ++pilots;
            } else {
              ASSERT_EQ(std::complex<double>(got.real(), got.imag()), ref.values[((f * k_count + k) * mr + rx) * mt + tx])
                  << "frame " << f << " tone " << k << " rx " << rx;
              ++equal;
            }
          }
        }
      }
    }
    EXPECT_EQ(pilots, parsed.records.size() * plan->pilots.size() * mr * mt);
    const auto c = import_feitcsi(path, {});
    EXPECT_EQ(c.num_rows(), parsed.records.size());
    EXPECT_EQ(c.numerology.used_subcarriers.size(), k_count - plan->pilots.size());
    EXPECT_GT(equal, 0u);
  }
}


// Live input: records cut from a stream as they arrive, timed on the unwrapped FTM clock, each
// decoded onto the networks' grid as the importer decodes the file.
TEST(feitcsi_records, a_stream_cuts_times_and_decodes_like_the_importer) {
  std::vector<std::uint8_t> file;
  constructed_record r;
  for (std::uint32_t i = 0; i < 3; ++i) {
    r.ftm_clock = 4294967000u + 3200 * i;  // wraps after the first
    append(file, r);
  }
  constructed_record legacy = r;
  legacy.tones = 52;
  legacy.rate_flags = 1u << 8;
  append(file, legacy);
  const auto imported = import_feitcsi_bytes(file, {});
  ASSERT_EQ(imported.num_rows(), 3u);
  const std::size_t one = 272 + 4 * 56 * 2;
  EXPECT_EQ(record_length(record_format::feitcsi, std::span(file).first(one - 1)), 0u);  // incomplete
  EXPECT_EQ(record_length(record_format::feitcsi, file), one);
  record_clock clock(record_format::feitcsi);
  record_decoder decoder(record_format::feitcsi, imported.numerology, 2, 1);
  std::size_t at = 0, rows = 0;
  std::vector<double> times;
  while (at < file.size()) {
    const auto n = record_length(record_format::feitcsi, std::span(file).subspan(at));
    ASSERT_GT(n, 0u);
    const auto record = std::span(file).subspan(at, n);
    times.push_back(*clock.next(record));
    if (const auto row = decoder.decode(record, times.back())) {
      EXPECT_EQ(row->source_mac, r.mac);
      ASSERT_EQ(row->csi.size(), imported.row_size());
      EXPECT_TRUE(std::equal(row->csi.begin(), row->csi.end(), imported.csi.begin() + static_cast<std::ptrdiff_t>(rows * imported.row_size())));
      EXPECT_DOUBLE_EQ(times.back(), imported.time_s[rows]);
      ++rows;
    }
    at += n;
  }
  EXPECT_EQ(rows, 3u);
  EXPECT_NEAR(times[2] - times[0], 20e-6, 1e-12);
  EXPECT_EQ(decoder.report().dropped.at("another shape: 2 x 1 antennas, W = 64 (48 trained tones) (the networks': 2 x 1 antennas, W = 64 (52 trained tones))"), 1u);
  auto damaged = file;
  damaged[0] ^= 4;  // the first record's size no longer matches its counts
  EXPECT_THROW(record_length(record_format::feitcsi, damaged), error);
}

}  // namespace
}  // namespace csipos::capture
