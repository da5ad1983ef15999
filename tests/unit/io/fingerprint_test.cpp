// SPDX-License-Identifier: MIT
// Dataset fingerprints by version: version 2 is FNV-1a of the positions' bytes (core/fnv1a.h),
// version 1 the same walk from the legacy offset basis; files record which, and a file written
// before versions reads as version 1.
#include "csipos/core/error.h"
#include "csipos/core/fnv1a.h"
#include "csipos/io/fingerprint.h"
#include "csipos/io/prediction_file.h"
#include "dataset_test_support.h"

#include <H5Cpp.h>
#include <fmt/format.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace csipos::io {
namespace {

using testing::HasSubstr;

// The FNV-1a walk written out, independent of core/fnv1a.h.
std::uint64_t fnv_by_hand(const std::vector<double>& values, std::uint64_t basis) {
  const auto* bytes = reinterpret_cast<const unsigned char*>(values.data());
  for (std::size_t i = 0; i < values.size() * sizeof(double); ++i) basis = (basis ^ bytes[i]) * 1099511628211ull;
  return basis;
}

TEST(dataset_fingerprint, each_version_is_its_own_hash_of_the_positions) {
  testing_support::temp_dir dir("fingerprint");
  testing_support::write_random_dataset(dir / "d.h5", testing_support::small_header(), 2, 5);
  const dataset_reader reader(dir / "d.h5");
  const auto positions = reader.read_positions();
  EXPECT_EQ(dataset_fingerprint(reader), fmt::format("10 rows, positions fnv1a {:016x}", fnv_by_hand(positions, 14695981039346656037ull)));
  EXPECT_EQ(dataset_fingerprint(reader, 1), fmt::format("10 rows, positions fnv1a {:016x}", fnv_by_hand(positions, 1469598103934665603ull)));
  EXPECT_NE(dataset_fingerprint(reader, 1), dataset_fingerprint(reader, 2));
  EXPECT_EQ(fnv1a(std::string_view("a")), 0xaf63dc4c8601ec8cull);  // FNV-1a's published value for "a"
  EXPECT_THAT([&] { dataset_fingerprint(reader, 3); }, testing::ThrowsMessage<error>(HasSubstr("version 3")));
}

TEST(dataset_fingerprint, files_record_their_version_and_older_files_are_version_1) {
  testing_support::temp_dir dir("fingerprint-files");
  prediction_file p;
  p.num_rows = 1;
  p.positions_est = {1.0, 2.0};
  p.source_rows = {0};
  p.source_fingerprint = "1 rows, positions fnv1a 0123456789abcdef";
  write_prediction_file(dir / "p.h5", p);
  EXPECT_EQ(read_prediction_file(dir / "p.h5").fingerprint_version, fingerprint_version);
  {
    H5::H5File f((dir / "p.h5").string(), H5F_ACC_RDWR);
    f.removeAttr("fingerprint_version");  // as written before fingerprint versions (and checksums)
    if (f.attrExists("xxh3_64")) f.removeAttr("xxh3_64");
  }
  EXPECT_EQ(read_prediction_file(dir / "p.h5").fingerprint_version, 1);
  p.fingerprint_version = 7;
  write_prediction_file(dir / "q.h5", p);
  EXPECT_THAT([&] { read_prediction_file(dir / "q.h5"); },
              testing::ThrowsMessage<error>(HasSubstr("'fingerprint_version' = 7; this csipos knows versions 1 to 2")));
}

}  // namespace
}  // namespace csipos::io
