// SPDX-License-Identifier: MIT
#include "csipos/core/error.h"
#include "csipos/io/feature_file.h"
#include "dataset_test_support.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace csipos::io {
namespace {

TEST(feature_file, round_trip_keeps_rows_and_attributes) {
  testing_support::temp_dir dir("features");
  feature_file_header h{.type = "autocorr-freq", .delay = "ls", .cp_length = 64, .first_tap = -4,
                        .num_rx = 4, .num_tx = 2, .ap = 1, .per_tx = true, .compact = false,
                        .num_dims = 2, .row_shape = {2, 3}, .source = "train.h5"};
  {
    feature_writer w(dir / "f.h5", h);
    const std::vector<float> f{1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
    const std::vector<double> p{0.5, 1.5, 2.5, 3.5};
    const std::vector<std::int64_t> rows{3, 7};
    w.append(2, f, p, rows);
    w.append(0, {}, {}, {});
    w.commit(5);
  }
  const auto file = read_feature_file(dir / "f.h5");
  EXPECT_EQ(file.num_rows, 2u);
  EXPECT_EQ(file.header.row_shape, (std::vector<std::size_t>{2, 3}));
  EXPECT_EQ(file.header.type, "autocorr-freq");
  EXPECT_EQ(file.header.first_tap, -4);
  EXPECT_EQ(file.header.ap, 1);
  EXPECT_TRUE(file.header.per_tx);
  EXPECT_EQ(file.features[11], 12.0f);
  EXPECT_EQ(file.positions[3], 3.5);
  EXPECT_EQ(file.source_rows[1], 7);
  EXPECT_EQ(file.num_dropped, 5u);
}

TEST(feature_file, uncommitted_writer_leaves_nothing_and_a_dataset_is_not_a_features_file) {
  testing_support::temp_dir dir("features");
  {
    feature_writer w(dir / "f.h5", {.type = "autocorr", .delay = "ls", .row_shape = {4}});
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "f.h5"));
  EXPECT_FALSE(std::filesystem::exists(dir / "f.h5.partial"));
  testing_support::write_random_dataset(dir / "d.h5", testing_support::small_header(), 1, 3);
  EXPECT_THAT([&] { read_feature_file(dir / "d.h5"); },
              testing::ThrowsMessage<error>(testing::HasSubstr("not a csipos features file")));
}

}  // namespace
}  // namespace csipos::io
