// SPDX-License-Identifier: MIT
#include "csipos/core/error.h"
#include "csipos/io/feature_file.h"
#include "dataset_test_support.h"

#include <H5Cpp.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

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

// The header and the arrays are checksummed together (xxh3_64): one changed attribute or value
// is a damaged file.
TEST(feature_file, a_changed_attribute_or_value_is_damage) {
  testing_support::temp_dir dir("features");
  const feature_file_header h{.type = "autocorr", .delay = "ls", .cp_length = 16, .num_rx = 1, .num_tx = 1, .row_shape = {3}, .source = "t.h5"};
  {
    feature_writer w(dir / "f.h5", h);
    const std::vector<float> f{1, 2, 3, 4, 5, 6};
    const std::vector<double> p{0.5, 1.5, 2.5, 3.5};
    const std::vector<std::int64_t> rows{0, 1};
    w.append(2, f, p, rows);
    w.commit(0);
  }
  EXPECT_NO_THROW(read_feature_file(dir / "f.h5"));
  std::filesystem::copy_file(dir / "f.h5", dir / "attr.h5");
  std::filesystem::copy_file(dir / "f.h5", dir / "value.h5");
  {
    H5::H5File f((dir / "attr.h5").string(), H5F_ACC_RDWR);
    const std::int64_t taps = 17;
    f.openAttribute("cp_length").write(H5::PredType::NATIVE_INT64, &taps);
    H5::H5File g((dir / "value.h5").string(), H5F_ACC_RDWR);
    std::vector<float> x(6);
    auto d = g.openDataSet("features");
    d.read(x.data(), H5::PredType::NATIVE_FLOAT);
    x[4] = std::nextafter(x[4], 10.0f);
    d.write(x.data(), H5::PredType::NATIVE_FLOAT);
  }
  for (const char* name : {"attr.h5", "value.h5"}) {
    EXPECT_THAT([&] { read_feature_file(dir / name); },
                testing::ThrowsMessage<error>(testing::HasSubstr("do not match their checksum (xxh3_64): the file is damaged")))
        << name;
  }
}

}  // namespace
}  // namespace csipos::io
