// SPDX-License-Identifier: MIT
#include "csipos/core/error.h"
#include "csipos/io/point_file.h"
#include "dataset_test_support.h"

#include <H5Cpp.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

namespace csipos::io {
namespace {

using testing::HasSubstr;

TEST(point_file, csv_with_header_comments_and_blank_lines) {
  testing_support::temp_dir dir("points");
  std::ofstream(dir / "g.csv") << "x,y\n# survey of 2026-12-01\n0.5, 1.0\n\n1.5,2.25\r\n3,4\n";
  const auto p = read_point_file(dir / "g.csv");
  EXPECT_EQ(p.num_dims, 2);
  EXPECT_EQ(p.points, (std::vector<double>{0.5, 1.0, 1.5, 2.25, 3, 4}));
}

// A survey's coordinates file is its grid: the header's x and y (and z) columns, wherever they are.
TEST(point_file, a_header_naming_x_and_y_among_other_columns_selects_them) {
  testing_support::temp_dir dir("points");
  std::ofstream(dir / "s.csv") << "file,x,y\np1.dat,0.5,1.0\np2.dat,1.5,2.25\n";
  const auto p = read_point_file(dir / "s.csv");
  EXPECT_EQ(p.num_dims, 2);
  EXPECT_EQ(p.points, (std::vector<double>{0.5, 1.0, 1.5, 2.25}));
  std::ofstream(dir / "t.csv") << "z,label,y,x\n3,a,2,1\n";
  const auto q = read_point_file(dir / "t.csv");
  EXPECT_EQ(q.num_dims, 3);
  EXPECT_EQ(q.points, (std::vector<double>{1, 2, 3}));
  std::ofstream(dir / "u.csv") << "file,x,y\np1.dat,0.5\n";
  EXPECT_THROW(read_point_file(dir / "u.csv"), error);
  // Read by name in any order: "y,x" is not "x,y".
  std::ofstream(dir / "yx.csv") << "y,x\n1.6,4.1\n";
  EXPECT_EQ(read_point_file(dir / "yx.csv").points, (std::vector<double>{4.1, 1.6}));
  std::ofstream(dir / "xz.csv") << "x,z\n1,2\n";  // names one axis of two: which is the other?
  EXPECT_THROW(read_point_file(dir / "xz.csv"), error);
}

TEST(point_file, csv_errors_name_file_and_line) {
  testing_support::temp_dir dir("points");
  std::ofstream(dir / "a.csv") << "1,2\n3,4,5\n";
  EXPECT_THAT([&] { read_point_file(dir / "a.csv"); },
              testing::ThrowsMessage<error>(HasSubstr("line 2 has 3 coordinates, earlier lines 2")));
  std::ofstream(dir / "b.csv") << "1,2\n3,abc\n";
  EXPECT_THAT([&] { read_point_file(dir / "b.csv"); },
              testing::ThrowsMessage<error>(HasSubstr("line 2: 'abc' is not a number")));
  EXPECT_THAT([&] { read_point_file(dir / "none.csv"); },
              testing::ThrowsMessage<error>(HasSubstr("no such file")));
  EXPECT_THAT([&] { read_point_file(dir / "g.json"); },
              testing::ThrowsMessage<error>(HasSubstr("unknown grid file type '.json'")));
}

TEST(point_file, hdf5_grid_points) {
  testing_support::temp_dir dir("points");
  {
    H5::H5File f((dir / "g.h5").string(), H5F_ACC_TRUNC);
    const hsize_t dims[2] = {2, 3};
    const double v[6] = {0, 1, 2, 3, 4, 5};
    f.createDataSet("grid_points", H5::PredType::IEEE_F64LE, H5::DataSpace(2, dims))
        .write(v, H5::PredType::NATIVE_DOUBLE);
  }
  const auto p = read_point_file(dir / "g.h5");
  EXPECT_EQ(p.num_dims, 3);
  EXPECT_EQ(p.points[5], 5.0);
}

}  // namespace
}  // namespace csipos::io
