// SPDX-License-Identifier: MIT
// Ground-truth alignment, surveys and multi-campaign matching on constructed inputs with known
// answers.
#include "csipos/core/error.h"
#include "csipos/capture/capture_import.h"
#include "csipos/io/dataset.h"
#include "csipos/capture/ground_truth.h"
#include "csipos/capture/match.h"
#include "unit/io/dataset_test_support.h"
#include "intel5300_writer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

namespace csipos::capture {
namespace testing_support = io::testing_support;
namespace {

using testing::HasSubstr;
using testing_support::temp_dir;

void write(const std::filesystem::path& p, const std::string& text) { std::ofstream(p) << text; }

TEST(ground_truth, interpolates_with_clock_offset_and_drops_gaps_and_uncovered_rows) {
  temp_dir dir("gt");
  // Milliseconds and millimetres, rows out of order, x = t - 1 s, y = 2 x, and tracking lost
  // between 1.3 and 2.0 s.
  write(dir / "gt.csv", "# mocap\nt_ms,px,py\n1000,0,0\n2100,1100,2200\n1200,200,400\n1100,100,200\n"
                        "1300,300,600\n2000,1000,2000\n");
  ground_truth_format f;
  f.time_column = "t_ms";
  f.x_column = "px";
  f.y_column = "py";
  f.time_unit_s = 1e-3;
  f.position_unit_m = 1e-3;
  const auto g = read_ground_truth(dir / "gt.csv", f);
  ASSERT_EQ(g.time_s.size(), 6u);
  EXPECT_EQ(g.time_s.front(), 1.0);
  // The CSI clock runs 0.25 s behind the mocap clock.
  const std::vector<double> csi{0.5, 0.8, 0.95, 1.2, 1.8, 2.0};
  alignment_config c;
  c.clock_offset_s = 0.25;
  c.max_gap_s = 0.2;
  const auto a = align_to_ground_truth(csi, g, c);
  // 0.75 s: before coverage; 1.05 -> x 0.05; 1.2 -> 0.2 (a sample); 1.45: in the gap;
  // 2.05 -> 1.05; 2.25: after coverage.
  EXPECT_EQ(a.rows, (std::vector<std::size_t>{1, 2, 4}));
  EXPECT_NEAR(a.positions[0], 0.05, 1e-12);
  EXPECT_NEAR(a.positions[1], 0.10, 1e-12);
  EXPECT_NEAR(a.positions[2], 0.2, 1e-12);
  EXPECT_NEAR(a.positions[4], 1.05, 1e-12);
  EXPECT_EQ(a.outside_coverage, 2u);
  EXPECT_EQ(a.in_gaps, 1u);
  c.max_gap_s = 1.0;
  const auto b = align_to_ground_truth(csi, g, c);
  ASSERT_EQ(b.rows.size(), 4u);
  EXPECT_NEAR(b.positions[4], 0.45, 1e-12);  // interpolated across the gap, still linear
  // Frames logged at the ground truth's first and last instants, as a pcap's microseconds
  // round them: covered; 2 us beyond is not.
  c.clock_offset_s = 0.0;
  const auto ends = align_to_ground_truth({1.0 - 0.9e-6, 2.1 + 0.9e-6, 2.1 + 2e-6}, g, c);
  EXPECT_EQ(ends.rows, (std::vector<std::size_t>{0, 1}));
  EXPECT_NEAR(ends.positions[2], 1.1, 1e-12);
  EXPECT_EQ(ends.outside_coverage, 1u);
  // Samples exactly --max-gap-s apart (as decimal times round) leave no gap between them.
  ground_truth every_tenth;
  every_tenth.num_dims = 2;
  for (int i = 0; i < 100; ++i) {
    every_tenth.time_s.push_back(12.5 + i * 0.1);
    every_tenth.positions.insert(every_tenth.positions.end(), {2.0 + 0.001 * i, 3.0});
  }
  std::vector<double> midway;
  for (int i = 0; i < 99; ++i) midway.push_back(12.55 + i * 0.1);
  alignment_config tenth;
  tenth.max_gap_s = 0.1;
  const auto all = align_to_ground_truth(midway, every_tenth, tenth);
  EXPECT_EQ(all.rows.size(), 99u);
  EXPECT_EQ(all.in_gaps, 0u);
  write(dir / "dup.csv", "time,x,y\n1,0,0\n1,1,1\n");
  try {
    read_ground_truth(dir / "dup.csv", {});
    FAIL();
  } catch (const error& e) {
    EXPECT_THAT(e.what(), HasSubstr("line 3"));
  }
  write(dir / "bad.csv", "time,x,y\n1,0,zero\n2,1,1\n");
  EXPECT_THROW(read_ground_truth(dir / "bad.csv", {}), error);
  EXPECT_THROW(read_ground_truth(dir / "gt.csv", {}), error);  // no column 'time'
}

TEST(match, pairs_nearest_first_each_sample_once) {
  // a: three points; b: two near a[0] (2 cm and 1 cm), one near a[2], one far away.
  const std::vector<double> a{0, 0, 1, 0, 2, 0};
  const std::vector<double> b{0.02, 0, 0.01, 0, 2.0, 0.025, 5, 5};
  const auto pairs = match_positions(a, b, 2, 0.03);
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[0], (std::pair<std::size_t, std::size_t>{0, 1}));
  EXPECT_EQ(pairs[1], (std::pair<std::size_t, std::size_t>{2, 2}));
  EXPECT_THROW(match_positions(a, b, 2, 0.0), error);
}

TEST(match, brute_force_agrees_on_random_tracks) {
  rng r(3);
  std::vector<double> a, b;
  for (int i = 0; i < 400; ++i) a.push_back(r.uniform(0, 2)), a.push_back(r.uniform(0, 2));
  for (int i = 0; i < 400; ++i) b.push_back(r.uniform(0, 2)), b.push_back(r.uniform(0, 2));
  const auto pairs = match_positions(a, b, 2, 0.05);
  // Every pair is within the distance, each index once; and no unused a, b pair is within it.
  std::vector<int> ua(400, 0), ub(400, 0);
  for (const auto& [i, j] : pairs) {
    EXPECT_LE(std::hypot(a[2 * i] - b[2 * j], a[2 * i + 1] - b[2 * j + 1]), 0.05);
    EXPECT_EQ(ua[i]++, 0);
    EXPECT_EQ(ub[j]++, 0);
  }
  for (std::size_t i = 0; i < 400; ++i) {
    for (std::size_t j = 0; j < 400; ++j) {
      if (!ua[i] && !ub[j]) {
        EXPECT_GT(std::hypot(a[2 * i] - b[2 * j], a[2 * i + 1] - b[2 * j + 1]), 0.05);
      }
    }
  }
  EXPECT_GT(pairs.size(), 20u);
}

TEST(match, datasets_become_one_multi_ap_dataset) {
  temp_dir dir("match");
  io::dataset_header h = testing_support::small_header();
  h.aps.resize(1);  // one 4 x 2 AP per campaign
  h.has_valid = false;
  const auto write_campaign = [&](const std::string& name, const std::vector<double>& xy, float tag) {
    h.aps[0].name = name == "a.h5" ? "hall" : "desk";  // each campaign its own AP
    io::dataset_writer w(dir / name, h);
    auto c = io::make_chunk(h, xy.size() / 2);
    c.positions = xy;
    for (std::size_t i = 0; i < c.num_samples; ++i) {
      c.time_s[i] = static_cast<double>(i);
      for (const int s : h.numerology.used_subcarriers) {
        c.csi[0][(i * 64 + static_cast<std::size_t>(s)) * 8] = cf32(tag, static_cast<float>(i));
      }
    }
    w.append(c);
    w.commit();
  };
  write_campaign("a.h5", {0, 0, 1, 1, 2, 2}, 1.0f);
  write_campaign("b.h5", {2.01, 2, 9, 9, 0, 0.02}, 2.0f);
  const auto report = match_datasets({dir / "a.h5", dir / "b.h5"}, dir / "ab.h5", 0.03);
  EXPECT_EQ(report.rows_out, 2u);
  EXPECT_NEAR(report.max_distance_m, 0.02, 1e-12);
  const io::dataset_reader m(dir / "ab.h5");
  ASSERT_EQ(m.header().aps.size(), 2u);
  EXPECT_EQ(m.header().aps[0].name, "hall");
  EXPECT_EQ(m.header().aps[1].name, "desk");
  const auto rows = m.read(0, 2);
  // Output row 0 = a[0] with b[2]; row 1 = a[2] with b[0]; positions are the means.
  EXPECT_NEAR(rows.positions[1], 0.01, 1e-12);
  EXPECT_NEAR(rows.positions[2], 2.005, 1e-12);
  const std::size_t probe = static_cast<std::size_t>(h.numerology.used_subcarriers[0]) * 8;
  EXPECT_EQ(rows.csi[0][probe], cf32(1.0f, 0.0f));
  EXPECT_EQ(rows.csi[1][probe], cf32(2.0f, 2.0f));
  EXPECT_EQ(rows.csi[1][64 * 8 + probe], cf32(2.0f, 0.0f));
  EXPECT_EQ(rows.time_s[1], 2.0);
  EXPECT_THROW(match_datasets({dir / "a.h5"}, dir / "x.h5", 0.03), error);
  // Two campaigns imported with one AP name: refused before any work, nothing written.
  h.aps[0].name = "hall";
  { io::dataset_writer w(dir / "c.h5", h); w.append(io::make_chunk(h, 0)); w.commit(); }
  EXPECT_THAT([&] { match_datasets({dir / "a.h5", dir / "c.h5"}, dir / "ac.h5", 0.03); },
              testing::ThrowsMessage<error>(testing::HasSubstr("both have an AP named 'hall'; import each campaign with its own --ap-name")));
  EXPECT_FALSE(std::filesystem::exists(dir / "ac.h5"));
}

TEST(survey, imports_listed_files_skips_unlisted_and_rejects_missing) {
  temp_dir dir("survey");
  // Three copies of a constructed 26-record log.
  std::vector<std::uint8_t> log;
  testing_support::bfee_record record;
  record.raw_csi.assign(2 * 30 * 3 * 2, 7);
  for (std::uint32_t i = 0; i < 26; ++i) {
    record.timestamp_low = 1000 + 10'000 * i;
    testing_support::append_intel5300_record(log, record);
  }
  std::filesystem::create_directories(dir / "caps");
  for (const char* name : {"caps/p1.dat", "caps/p2.dat", "caps/notes.dat"}) {
    std::ofstream(dir / name, std::ios::binary).write(reinterpret_cast<const char*>(log.data()), static_cast<std::streamsize>(log.size()));
  }
  write(dir / "coords.csv", "file,x,y\np1.dat,1.0,2.0\np2.dat,3.0,4.0\n");
  capture_import_options o;
  const auto s = import_survey(capture_format::intel5300, dir / "caps", dir / "coords.csv", o, 10);
  EXPECT_EQ(s.files_used, 2u);
  EXPECT_EQ(s.capture.num_rows(), 20u);
  EXPECT_EQ(s.unlisted_files, (std::vector<std::string>{"notes.dat"}));
  EXPECT_EQ(s.positions[0], 1.0);
  EXPECT_EQ(s.positions[2 * 10 + 1], 4.0);
  EXPECT_EQ(s.capture.report.dropped.at("beyond --max-per-file"), 32u);
  write(dir / "missing.csv", "file,x,y\np1.dat,1,2\np9.dat,0,0\n");
  try {
    import_survey(capture_format::intel5300, dir / "caps", dir / "missing.csv", o);
    FAIL();
  } catch (const error& e) {
    EXPECT_THAT(e.what(), HasSubstr("line 3: 'p9.dat' does not exist"));
  }
}

// A real survey has a few files logged with another antenna count: the files of the survey's
// shape (most rows, or --select-antennas) are imported, the others left out, named and counted.
TEST(survey, files_of_another_shape_are_left_out_not_fatal) {
  temp_dir dir("survey-shapes");
  const auto log_of = [](std::uint8_t num_tx, std::uint32_t n) {
    std::vector<std::uint8_t> log;
    testing_support::bfee_record record;
    record.num_tx = num_tx;
    record.raw_csi.assign(2 * 30 * 3 * num_tx, 5);
    for (std::uint32_t i = 0; i < n; ++i) {
      record.timestamp_low = 1000 + 10'000 * i;
      testing_support::append_intel5300_record(log, record);
    }
    return log;
  };
  std::filesystem::create_directories(dir / "caps");
  const auto put = [&](const char* name, const std::vector<std::uint8_t>& log) {
    std::ofstream(dir / "caps" / name, std::ios::binary).write(reinterpret_cast<const char*>(log.data()), static_cast<std::streamsize>(log.size()));
  };
  put("p1.dat", log_of(2, 6));
  put("p2.dat", log_of(1, 8));  // one TX antenna: more rows than either other file, fewer than both
  put("p3.dat", log_of(2, 5));
  write(dir / "coords.csv", "file,x,y\np1.dat,1,1\np2.dat,2,2\np3.dat,3,3\n");
  const auto s = import_survey(capture_format::intel5300, dir / "caps", dir / "coords.csv", {});
  EXPECT_EQ(s.files_used, 2u);
  EXPECT_EQ(s.capture.num_rows(), 11u);
  EXPECT_EQ(s.capture.num_tx, 2);
  EXPECT_EQ(s.other_shape_files, (std::vector<std::string>{"p2.dat: 3 x 1 antennas, W = 64 (30 trained tones)"}));
  EXPECT_EQ(s.capture.report.dropped.at("another shape: 3 x 1 antennas, W = 64 (30 trained tones)"), 8u);
  EXPECT_EQ(s.capture.report.packets_read, 19u);
  ASSERT_EQ(s.positions.size(), 22u);  // p1's six rows at (1, 1), then p3's five at (3, 3)
  EXPECT_EQ(s.positions[2 * 5], 1.0);
  EXPECT_EQ(s.positions[2 * 6], 3.0);
  capture_import_options o;
  o.shape.num_tx = 1;
  o.intel5300.shape = o.shape;  // as csipos import sets both
  const auto one = import_survey(capture_format::intel5300, dir / "caps", dir / "coords.csv", o);
  EXPECT_EQ(one.capture.num_rows(), 8u);
  EXPECT_EQ(one.other_shape_files.size(), 2u);
  EXPECT_EQ(one.positions[0], 2.0);
  // A file mostly of another shape still gives the survey its frames of the survey's shape.
  auto mixed = log_of(1, 6);
  const auto two_tx = log_of(2, 4);
  mixed.insert(mixed.end(), two_tx.begin(), two_tx.end());
  put("p2.dat", mixed);  // 6 frames of 3 x 1, then 4 of 3 x 2: on its own it keeps 3 x 1
  const auto s2 = import_survey(capture_format::intel5300, dir / "caps", dir / "coords.csv", {});
  EXPECT_EQ(s2.files_used, 3u);
  EXPECT_EQ(s2.capture.num_rows(), 6u + 4u + 5u);
  EXPECT_TRUE(s2.other_shape_files.empty());
  EXPECT_EQ(s2.positions[2 * 6], 2.0);  // p2's four rows after p1's six
  EXPECT_EQ(s2.capture.report.dropped.at("another shape: 3 x 1 antennas, W = 64 (30 trained tones)"), 6u);
}

}  // namespace
}  // namespace csipos::capture
