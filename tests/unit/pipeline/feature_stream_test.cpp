// SPDX-License-Identifier: MIT
// Which receivers a model reads, as a value: one TX antenna's features are that slice of the
// AP's per-TX vector, stacked APs are their per-TX vectors concatenated, and a row is kept only
// when every chosen AP heard it.
#include "csipos/core/error.h"
#include "csipos/core/parallel.h"
#include "csipos/pipeline/feature_stream.h"
#include "csipos/pipeline/grid_spec.h"
#include "unit/io/dataset_test_support.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>

namespace csipos::pipeline {
namespace {

// The selection of AP `ap` by its index, as `--ap 1` gives it.
feature_selection selection(std::optional<int> ap, std::optional<int> tx, bool per_tx = true) {
  feature_selection s;
  s.features.type = features::feature_type::autocorr_freq;
  s.features.per_tx = per_tx;
  s.ap = ap ? std::optional(std::to_string(*ap)) : std::nullopt;
  s.tx = tx;
  return s;
}

TEST(feature_stream, one_tx_antenna_is_its_slice_of_the_per_tx_vector) {
  const auto h = io::testing_support::small_header();
  const auto chunk = io::testing_support::random_chunk(h, 40, 3);
  const chunk_feature_extractor all(h, "mem", selection(0, std::nullopt), 2), second(h, "mem", selection(0, 1), 2);
  chunk_feature_extractor::rows a, b;
  all.extract(chunk, a);
  second.extract(chunk, b);
  const std::size_t f = all.features_per_tx(0);
  ASSERT_EQ(second.num_features(), f);
  ASSERT_EQ(all.num_features(), 2 * f);
  for (std::size_t i = 0; i < chunk.num_samples; ++i) {
    for (std::size_t j = 0; j < f; ++j) ASSERT_EQ(b.values[i * f + j], a.values[i * 2 * f + f + j]);
  }
  EXPECT_EQ(a.keep, b.keep);
}

TEST(feature_stream, stacked_aps_concatenate_per_tx_vectors_and_keep_rows_every_ap_heard) {
  const auto h = io::testing_support::small_header();
  const auto chunk = io::testing_support::random_chunk(h, 40, 4);
  const chunk_feature_extractor stacked(h, "mem", selection(std::nullopt, std::nullopt, false), 1);
  const chunk_feature_extractor ap0(h, "mem", selection(0, std::nullopt), 1), ap1(h, "mem", selection(1, std::nullopt), 1);
  EXPECT_EQ(stacked.aps(), (std::vector<std::size_t>{0, 1}));
  chunk_feature_extractor::rows s, r0, r1;
  stacked.extract(chunk, s);
  ap0.extract(chunk, r0);
  ap1.extract(chunk, r1);
  const std::size_t f0 = ap0.num_features(), f1 = ap1.num_features();
  ASSERT_EQ(stacked.num_features(), f0 + f1);
  std::size_t heard_by_both = 0;
  for (std::size_t i = 0; i < chunk.num_samples; ++i) {
    const bool both = chunk.valid[0][i] && chunk.valid[1][i];
    heard_by_both += both;
    EXPECT_EQ(s.keep[i], both ? 1 : 0) << i;
    for (std::size_t j = 0; j < f0; ++j) ASSERT_EQ(s.values[i * (f0 + f1) + j], r0.values[i * f0 + j]);
    for (std::size_t j = 0; j < f1; ++j) ASSERT_EQ(s.values[i * (f0 + f1) + f0 + j], r1.values[i * f1 + j]);
  }
  EXPECT_EQ(s.not_heard, chunk.num_samples - heard_by_both);
  EXPECT_EQ(s.bad, 0u);
}

// An AP by its name reads what its index reads; a trained model keeps the name.
TEST(feature_stream, an_ap_by_name_is_the_ap_at_its_index) {
  const auto h = io::testing_support::small_header();
  auto by_name = selection(std::nullopt, std::nullopt);
  by_name.ap = "AP2";
  EXPECT_EQ(selected_aps(by_name, h, "mem"), (std::vector<std::size_t>{1}));
  EXPECT_EQ(selected_aps(selection(1, std::nullopt), h, "mem"), (std::vector<std::size_t>{1}));
  EXPECT_EQ(named_selection(selection(1, 0), h, "mem").receiver(), (receiver_id{.ap = "AP2", .tx = 0}));
  EXPECT_EQ(named_selection(selection(std::nullopt, 0), h, "mem").receiver(), std::nullopt);
  EXPECT_EQ(selected_aps(selection(std::nullopt, std::nullopt), h, "mem"), (std::vector<std::size_t>{0, 1}));
  // Two APs of one name (csipos match did not check before): the model keeps the index.
  auto twins = h;
  twins.aps[1].name = "AP1";
  EXPECT_EQ(named_selection(selection(1, 0), twins, "mem").ap, "1");
  EXPECT_EQ(selected_aps(named_selection(selection(1, 0), twins, "mem"), twins, "mem"), (std::vector<std::size_t>{1}));
}

TEST(feature_stream, a_receiver_that_does_not_exist_is_named_with_the_file) {
  const auto h = io::testing_support::small_header();
  EXPECT_THAT([&] { chunk_feature_extractor(h, "x.h5", selection(2, std::nullopt), 1); },
              testing::ThrowsMessage<error>(testing::AllOf(testing::HasSubstr("AP '2' does not exist"), testing::HasSubstr("'x.h5'"),
                                                           testing::HasSubstr("'AP1', 'AP2'"))));
  EXPECT_THAT([&] { chunk_feature_extractor(h, "x.h5", selection(1, 1), 1); },
              testing::ThrowsMessage<error>(testing::HasSubstr("TX antenna 1 does not exist")));
}

// 700 rows: several chunks, the last one short.
class stream_features_test : public testing::Test {
 protected:
  void SetUp() override {
    io::testing_support::write_random_dataset(dir_ / "d.h5", io::testing_support::small_header(), 7, 100);
  }
  io::testing_support::temp_dir dir_{"stream"};
};

TEST_F(stream_features_test, every_chunk_is_consumed_once_in_row_order_as_its_own_extraction_for_any_thread_count) {
  const io::dataset_reader reader(dir_ / "d.h5");
  const chunk_feature_extractor x(reader.header(), "d.h5", selection(0, std::nullopt), 1);
  ASSERT_EQ(reader.num_samples(), 700u);
  for (const int threads : {1, 2, 3}) {
    std::vector<std::size_t> firsts;
    stream_features(reader, x, threads, [&](std::size_t first, const io::dataset_chunk& chunk, chunk_feature_extractor::rows& rows) {
      firsts.push_back(first);
      chunk_feature_extractor::rows alone;
      x.extract(reader.read(first, chunk_rows), alone);
      EXPECT_EQ(chunk.num_samples, std::min(chunk_rows, 700 - first));
      EXPECT_EQ(rows.values, alone.values) << first;
      EXPECT_EQ(rows.keep, alone.keep) << first;
    });
    std::vector<std::size_t> every_chunk;
    for (std::size_t first = 0; first < 700; first += chunk_rows) every_chunk.push_back(first);
    ASSERT_GE(every_chunk.size(), 3u);
    EXPECT_EQ(firsts, every_chunk) << threads << " threads";
  }
}

TEST_F(stream_features_test, an_error_while_consuming_stops_every_worker_and_reaches_the_caller) {
  const io::dataset_reader reader(dir_ / "d.h5");
  const chunk_feature_extractor x(reader.header(), "d.h5", selection(0, std::nullopt), 1);
  for (const int threads : {1, 2, 3}) {
    std::vector<std::size_t> firsts;
    EXPECT_THAT([&] {
      stream_features(reader, x, threads, [&](std::size_t first, const io::dataset_chunk&, chunk_feature_extractor::rows&) {
        firsts.push_back(first);
        if (first == chunk_rows) throw error("disk full");
      });
    }, testing::ThrowsMessage<error>(testing::HasSubstr("disk full")));
    EXPECT_EQ(firsts, (std::vector<std::size_t>{0, chunk_rows})) << threads << " threads";
  }
}

TEST(grid_spec, counts_must_match_the_positions_dimension) {
  const auto h = io::testing_support::small_header();
  grid_spec spec;
  spec.counts = {5, 5, 5};
  EXPECT_THAT([&] { make_grid(spec, h, {}); }, testing::ThrowsMessage<error>(testing::HasSubstr("3 given, 2-D")));
  spec.counts = {5, 4};
  const auto g = make_grid(spec, h, {});  // the dataset's area
  EXPECT_EQ(g.size(), 20u);
}

TEST(parallel_for, every_index_runs_once_and_the_first_exception_reaches_the_caller) {
  for (const int threads : {1, 2, 5}) {
    std::vector<std::atomic<int>> seen(100);
    parallel_for(seen.size(), threads, [&](std::size_t i) { ++seen[i]; });
    for (const auto& s : seen) EXPECT_EQ(s.load(), 1);
    EXPECT_THROW(parallel_for(100, threads, [](std::size_t i) { if (i == 37) throw std::runtime_error("37"); }),
                 std::runtime_error);
  }
  parallel_for(0, 4, [](std::size_t) { FAIL(); });
}

}  // namespace
}  // namespace csipos::pipeline
