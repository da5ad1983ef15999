// SPDX-License-Identifier: MIT
#include "csipos/core/error.h"
#include "csipos/io/dataset.h"
#include "dataset_test_support.h"

#include <H5Cpp.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <thread>
#include <iterator>
#include <mutex>
#include <vector>

namespace csipos::io {
namespace {

using testing::HasSubstr;
using testing_support::temp_dir;

std::vector<char> file_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(dataset, round_trip_preserves_header_and_rows) {
  temp_dir dir("dataset");
  const auto header = testing_support::small_header();
  const auto written = testing_support::write_random_dataset(dir / "a.h5", header, 3, 10);

  const dataset_reader reader(dir / "a.h5");
  const auto& h = reader.header();
  EXPECT_EQ(reader.num_samples(), 30u);
  EXPECT_EQ(h.numerology.num_subcarriers, 64);
  EXPECT_EQ(h.numerology.cp_length, 16);
  EXPECT_DOUBLE_EQ(h.numerology.carrier_hz, 5.21e9);
  EXPECT_DOUBLE_EQ(h.numerology.bandwidth_hz, 20e6);
  EXPECT_DOUBLE_EQ(h.numerology.subcarrier_spacing_hz, 312.5e3);
  EXPECT_EQ(h.numerology.used_subcarriers, header.numerology.used_subcarriers);
  EXPECT_EQ(h.scenario, "unit-test");
  EXPECT_EQ(h.created_by, "csipos tests");
  EXPECT_EQ(h.area_max_m, header.area_max_m);
  ASSERT_EQ(h.aps.size(), 2u);
  EXPECT_EQ(h.aps[0].name, "AP1");
  EXPECT_EQ(h.aps[0].num_rx, 4);
  EXPECT_EQ(h.aps[1].num_tx, 1);
  ASSERT_TRUE(h.aps[0].position_m.has_value());
  EXPECT_DOUBLE_EQ((*h.aps[0].position_m)[2], 1.5);
  EXPECT_FALSE(h.aps[1].position_m.has_value());
  EXPECT_TRUE(h.has_time);
  EXPECT_TRUE(h.has_valid);

  // Read across HDF5 chunk boundaries (chunk height 7) and clipped at the end.
  const auto chunk = reader.read(5, 100);
  ASSERT_EQ(chunk.num_samples, 25u);
  for (std::size_t i = 0; i < 25 * 2; ++i) EXPECT_EQ(chunk.positions[i], written.positions[10 + i]);
  EXPECT_EQ(chunk.time_s[0], written.time_s[5]);
  std::vector<bool> trained(64, false);
  for (int i : header.numerology.used_subcarriers) trained[i] = true;
  for (std::size_t b = 0; b < 2; ++b) {
    const std::size_t row = 64u * header.aps[b].num_rx * header.aps[b].num_tx;
    const std::size_t per_tone = row / 64;
    for (std::size_t i = 0; i < chunk.csi[b].size(); ++i) {
      const cf32 expected = written.csi[b][5 * row + i];
      const bool tone_trained = trained[(i % row) / per_tone];
      ASSERT_EQ(chunk.csi[b][i], tone_trained ? expected : cf32(0.0f)) << b << " " << i;
    }
    for (std::size_t i = 0; i < 25; ++i) EXPECT_EQ(chunk.valid[b][i], written.valid[b][5 + i]);
  }
  EXPECT_EQ(reader.read_positions(), written.positions);
}

// The CSI is copied from the file outside the shared lock: threads reading at once get what a
// lone read gets, over reads that straddle the file's 7-row chunks.
TEST(dataset, threads_sharing_a_reader_and_a_lock_read_the_rows_a_lone_read_gives) {
  temp_dir dir("dataset");
  testing_support::write_random_dataset(dir / "a.h5", testing_support::small_header(), 4, 25);
  const dataset_reader reader(dir / "a.h5");
  std::mutex hdf5_calls;
  std::vector<dataset_chunk> got(10);
  std::vector<std::thread> threads;
  for (std::size_t t = 0; t < got.size(); ++t) {
    threads.emplace_back([&, t] { reader.read_into(10 * t, 11, got[t], hdf5_calls); });
  }
  for (auto& t : threads) t.join();
  // What HDF5 itself reads, through its own selection of the rows.
  H5::H5File file((dir / "a.h5").string(), H5F_ACC_RDONLY);
  H5::CompType complex64(sizeof(cf32));
  complex64.insertMember("r", 0, H5::PredType::NATIVE_FLOAT);
  complex64.insertMember("i", sizeof(float), H5::PredType::NATIVE_FLOAT);
  for (std::size_t b = 0; b < 2; ++b) {
    const H5::DataSet csi = file.openDataSet("ap/" + std::to_string(b) + "/csi");
    std::vector<cf32> all(csi.getSpace().getSimpleExtentNpoints());
    csi.read(all.data(), complex64);
    const std::size_t row = all.size() / 100;
    for (std::size_t t = 0; t < got.size(); ++t) {
      const std::size_t n = got[t].num_samples;
      ASSERT_EQ(got[t].csi[b].size(), n * row);
      EXPECT_TRUE(std::equal(got[t].csi[b].begin(), got[t].csi[b].end(), all.begin() + 10 * t * row)) << b << " " << t;
    }
  }
  for (std::size_t t = 0; t < got.size(); ++t) {
    const auto alone = reader.read(10 * t, 11);
    EXPECT_EQ(got[t].positions, alone.positions) << t;
    EXPECT_EQ(got[t].valid, alone.valid) << t;
  }
  EXPECT_EQ(got[9].num_samples, 10u);  // clipped to the 100 rows
}

// A file cut short after it was opened (HDF5 checked its size then) ends a read with the rows
// and the byte where it ends, not with rows of zeros.
TEST(dataset, a_file_truncated_while_open_is_an_error_naming_the_rows) {
  temp_dir dir("dataset");
  testing_support::write_random_dataset(dir / "a.h5", testing_support::small_header(), 4, 25);
  const dataset_reader reader(dir / "a.h5");
  (void)reader.read(0, 100);  // HDF5's own metadata, now cached
  std::filesystem::resize_file(dir / "a.h5", std::filesystem::file_size(dir / "a.h5") / 2);
  EXPECT_THAT([&] { (void)reader.read(90, 10); },
              testing::ThrowsMessage<error>(testing::AllOf(HasSubstr("a.h5"), HasSubstr("/ap/"), HasSubstr("rows 90..99"),
                                                           HasSubstr("truncated"))));
}

TEST(dataset, same_content_gives_byte_identical_files) {
  temp_dir dir("dataset");
  const auto header = testing_support::small_header();
  testing_support::write_random_dataset(dir / "a.h5", header, 2, 5);
  // HDF5 stamps objects with a time in seconds unless told not to; straddle a second boundary.
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  testing_support::write_random_dataset(dir / "b.h5", header, 2, 5);
  EXPECT_EQ(file_bytes(dir / "a.h5"), file_bytes(dir / "b.h5"));
}

TEST(dataset, a_failed_rename_names_the_file_and_leaves_no_partial) {
  temp_dir dir("dataset");
  const auto header = testing_support::small_header();
  dataset_writer writer(dir / "a.h5", header);
  writer.append(testing_support::random_chunk(header, 3, 1));
  // The name became a non-empty directory while the file was written: rename(2) fails.
  std::filesystem::create_directories(dir / "a.h5" / "x");
  EXPECT_THAT([&] { writer.commit(); }, testing::ThrowsMessage<error>(testing::HasSubstr("a.h5")));
  EXPECT_FALSE(std::filesystem::exists(dir / "a.h5.partial"));
  EXPECT_TRUE(std::filesystem::exists(dir / "a.h5" / "x"));
}

TEST(dataset, uncommitted_writer_leaves_no_file_and_keeps_the_old_one) {
  temp_dir dir("dataset");
  const auto header = testing_support::small_header();
  testing_support::write_random_dataset(dir / "a.h5", header, 1, 4);
  const auto before = file_bytes(dir / "a.h5");
  {
    dataset_writer writer(dir / "a.h5", header);
    writer.append(testing_support::random_chunk(header, 3, 1));
    EXPECT_TRUE(std::filesystem::exists(dir / "a.h5.partial"));
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "a.h5.partial"));
  EXPECT_EQ(file_bytes(dir / "a.h5"), before);
}

TEST(dataset, writer_rejects_wrong_shapes_and_non_finite_values) {
  temp_dir dir("dataset");
  const auto header = testing_support::small_header();
  dataset_writer writer(dir / "a.h5", header);
  auto c = testing_support::random_chunk(header, 3, 1);
  c.csi[1].pop_back();
  EXPECT_THAT([&] { writer.append(c); },
              testing::ThrowsMessage<error>(HasSubstr("AP 1 CSI has 575 values, expected 3 x 192")));
  c = testing_support::random_chunk(header, 3, 1);
  c.csi[0][64 * 8 + 8 * 10] = cf32(std::numeric_limits<float>::infinity(), 0.0f);
  EXPECT_THAT([&] { writer.append(c); },
              testing::ThrowsMessage<error>(HasSubstr("AP 0 CSI of row 1 is not finite")));
  c = testing_support::random_chunk(header, 3, 1);
  c.positions[5] = std::nan("");
  EXPECT_THAT([&] { writer.append(c); },
              testing::ThrowsMessage<error>(HasSubstr("position of row 2 is not finite")));
}

TEST(dataset, header_validator_names_each_invalid_field) {
  const auto good = testing_support::small_header();
  EXPECT_NO_THROW(validate(good));
  auto expect_invalid = [](const dataset_header& h, const char* text) {
    EXPECT_THAT([&] { validate(h); }, testing::ThrowsMessage<error>(HasSubstr(text)));
  };
  auto h = good;
  h.num_dims = 4;
  expect_invalid(h, "num_dims = 4");
  h = good;
  h.aps.clear();
  expect_invalid(h, "aps is empty");
  h = good;
  h.aps[1].num_rx = 0;
  expect_invalid(h, "aps[1].num_rx = 0");
  h = good;
  h.aps[0].num_tx = 65;
  expect_invalid(h, "aps[0].num_tx = 65");
  h = good;
  h.area_min_m = {0.0};
  expect_invalid(h, "area_min_m/area_max_m");
  h = good;
  h.area_min_m = {3.0, 0.0};
  expect_invalid(h, "area_min_m[0] = 3");
  h = good;
  h.numerology.cp_length = 0;
  expect_invalid(h, "cp_length");
  h = good;
  h.aps[1].name = "AP1";  // names identify APs
  expect_invalid(h, "aps[0] and aps[1] are both named 'AP1'");
  h = good;
  h.aps[0].name.clear();  // stored as "AP1", which AP 1 is named already
  h.aps[1].name = "AP1";
  expect_invalid(h, "both named 'AP1'");
}

// A receiver's AP is found by name; an index (`--ap 1`, checkpoints before names) where no AP
// has that name. The one place a name becomes a position in the file's layout.
TEST(dataset, an_ap_is_found_by_its_name_or_its_index) {
  auto h = testing_support::small_header();
  EXPECT_EQ(ap_index(h, "AP2", "d.h5"), 1u);
  EXPECT_EQ(ap_index(h, "1", "d.h5"), 1u);
  EXPECT_EQ(ap_index(h, "0", "d.h5"), 0u);
  EXPECT_THAT([&] { ap_index(h, "2", "d.h5"); },
              testing::ThrowsMessage<error>(HasSubstr("AP '2' does not exist: 'd.h5' has APs 'AP1', 'AP2' (or their indices 0..1)")));
  for (const char* bad : {"", "-1", "1x", " 1", "AP3"}) {
    EXPECT_THAT([&] { ap_index(h, bad, "d.h5"); }, testing::ThrowsMessage<error>(HasSubstr("does not exist"))) << bad;
  }
  h.aps[1].name = "0";  // digits are an index, even where a file of an earlier csipos has such a name
  EXPECT_EQ(ap_index(h, "0", "d.h5"), 0u);
  EXPECT_THAT([&] { validate(h); }, testing::ThrowsMessage<error>(HasSubstr("aps[1].name = '0'; a name of digits only")));
  h.aps[0].name.clear();  // an AP without a name goes by AP<b+1>, as the file stores it
  EXPECT_EQ(ap_index(h, "AP1", "d.h5"), 0u);
  EXPECT_EQ(ap_name(h, 0), "AP1");
  h.aps[1].name = "AP1";
  EXPECT_THAT([&] { ap_index(h, "AP1", "d.h5"); }, testing::ThrowsMessage<error>(HasSubstr("ambiguous")));
  EXPECT_EQ(ap_index(h, "1", "d.h5"), 1u);  // by index it is still found
}

}  // namespace
}  // namespace csipos::io
