// SPDX-License-Identifier: MIT
// The reader must refuse every malformed file with one line naming the file and the problem.
// Each test writes a good file, breaks one thing with the raw HDF5 C API, and checks the message.
#include "csipos/core/error.h"
#include "csipos/io/dataset.h"
#include "dataset_test_support.h"

#include <hdf5.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>

namespace csipos::io {
namespace {

using testing::AllOf;
using testing::HasSubstr;
using testing_support::temp_dir;

class dataset_reader_rejects : public testing::Test {
 protected:
  void SetUp() override {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    testing_support::write_random_dataset(path_, testing_support::small_header(), 2, 6);
  }

  // Applies `edit` to the open file, then expects the reader to throw a message containing the
  // file name and `text`.
  void expect_rejected(const std::function<void(hid_t)>& edit, const std::string& text) {
    const hid_t file = H5Fopen(path_.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    edit(file);
    H5Fclose(file);
    expect_read_fails(text);
  }

  void expect_read_fails(const std::string& text) {
    EXPECT_THAT([&] { dataset_reader reader(path_); reader.read(0, 1000); },
                testing::ThrowsMessage<error>(
                    AllOf(HasSubstr("cannot read '" + path_.string() + "'"), HasSubstr(text))));
  }

  // Replaces a 1-D float64 dataset by one of length n.
  static void replace_1d(hid_t file, const char* name, hsize_t n) {
    H5Ldelete(file, name, H5P_DEFAULT);
    const hid_t space = H5Screate_simple(1, &n, nullptr);
    const hid_t d = H5Dcreate2(file, name, H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT,
                               H5P_DEFAULT);
    std::vector<double> zeros(n, 0.0);
    H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, zeros.data());
    H5Dclose(d);
    H5Sclose(space);
  }

  temp_dir dir_{"rejects"};
  std::filesystem::path path_ = dir_ / "good.h5";
};

TEST_F(dataset_reader_rejects, a_missing_file) {
  path_ = dir_ / "absent.h5";
  expect_read_fails("no such file");
}

TEST_F(dataset_reader_rejects, a_file_that_is_not_hdf5) {
  std::ofstream(path_) << "x,y\n1,2\n";
  expect_read_fails("not an HDF5 file");
}

TEST_F(dataset_reader_rejects, a_truncated_file) {
  const auto size = std::filesystem::file_size(path_);
  std::filesystem::resize_file(path_, size / 2);
  expect_read_fails("truncated");
}

TEST_F(dataset_reader_rejects, a_missing_root_attribute) {
  expect_rejected([](hid_t f) { H5Adelete(f, "carrier_hz"); }, "missing attribute 'carrier_hz'");
}

TEST_F(dataset_reader_rejects, a_missing_ap_attribute) {
  expect_rejected([](hid_t f) { H5Adelete_by_name(f, "ap/1", "num_rx", H5P_DEFAULT); },
                  "/ap/1: missing attribute 'num_rx'");
}

TEST_F(dataset_reader_rejects, a_foreign_format_and_a_future_version) {
  expect_rejected(
      [](hid_t f) {
        const hid_t attr = H5Aopen(f, "version", H5P_DEFAULT);
        const long long v = 7;
        H5Awrite(attr, H5T_NATIVE_LLONG, &v);
        H5Aclose(attr);
      },
      "dataset version 7 is not supported");
}

TEST_F(dataset_reader_rejects, time_with_the_wrong_number_of_rows) {
  expect_rejected([](hid_t f) { replace_1d(f, "time_s", 11); },
                  "/time_s has shape [11], expected [12]");
}

TEST_F(dataset_reader_rejects, csi_whose_antenna_count_disagrees_with_the_attributes) {
  expect_rejected(
      [](hid_t f) {
        const hid_t g = H5Gopen2(f, "ap/0", H5P_DEFAULT);
        const hid_t attr = H5Aopen(g, "num_rx", H5P_DEFAULT);
        const long long v = 2;
        H5Awrite(attr, H5T_NATIVE_LLONG, &v);
        H5Aclose(attr);
        H5Gclose(g);
      },
      "/ap/0/csi has shape [12, 64, 4, 2], expected [12, 64, 2, 2]");
}

TEST_F(dataset_reader_rejects, a_gap_in_the_ap_numbering) {
  expect_rejected([](hid_t f) { H5Lmove(f, "ap/1", f, "ap/5", H5P_DEFAULT, H5P_DEFAULT); },
                  "/ap/1 is missing");
}

TEST_F(dataset_reader_rejects, used_subcarriers_out_of_range) {
  expect_rejected(
      [](hid_t f) {
        const hid_t d = H5Dopen2(f, "subcarriers_used", H5P_DEFAULT);
        std::vector<int> used(56);
        H5Dread(d, H5T_NATIVE_INT, H5S_ALL, H5S_ALL, H5P_DEFAULT, used.data());
        used.back() = 64;
        H5Dwrite(d, H5T_NATIVE_INT, H5S_ALL, H5S_ALL, H5P_DEFAULT, used.data());
        H5Dclose(d);
      },
      "used_subcarriers contains 64");
}

void write_one_csi_value(hid_t file, hsize_t row, float value) {
  const hid_t d = H5Dopen2(file, "ap/0/csi", H5P_DEFAULT);
  const hid_t type = H5Tcreate(H5T_COMPOUND, 8);
  H5Tinsert(type, "r", 0, H5T_NATIVE_FLOAT);
  H5Tinsert(type, "i", 4, H5T_NATIVE_FLOAT);
  const hid_t space = H5Dget_space(d);
  // Subcarrier 32 + 5 is trained in VHT20.
  const hsize_t start[4] = {row, 37, 1, 0}, count[4] = {1, 1, 1, 1};
  H5Sselect_hyperslab(space, H5S_SELECT_SET, start, nullptr, count, nullptr);
  const hid_t mem = H5Screate_simple(4, count, nullptr);
  const float v[2] = {value, 0.0f};
  H5Dwrite(d, type, mem, space, H5P_DEFAULT, v);
  H5Sclose(mem);
  H5Sclose(space);
  H5Tclose(type);
  H5Dclose(d);
}

TEST_F(dataset_reader_rejects, nan_csi) {
  expect_rejected([](hid_t f) { write_one_csi_value(f, 9, std::nanf("")); },
                  "/ap/0/csi row 9 has a non-finite value");
}

TEST_F(dataset_reader_rejects, infinite_csi) {
  expect_rejected([](hid_t f) { write_one_csi_value(f, 3, INFINITY); },
                  "/ap/0/csi row 3 has a non-finite value");
}

TEST_F(dataset_reader_rejects, csi_that_is_not_complex) {
  expect_rejected(
      [](hid_t f) {
        H5Ldelete(f, "ap/1/csi", H5P_DEFAULT);
        const hsize_t dims[4] = {12, 64, 3, 1};
        const hid_t space = H5Screate_simple(4, dims, nullptr);
        H5Dclose(H5Dcreate2(f, "ap/1/csi", H5T_IEEE_F32LE, space, H5P_DEFAULT, H5P_DEFAULT,
                            H5P_DEFAULT));
        H5Sclose(space);
      },
      "/ap/1/csi must be complex");
}

}  // namespace
}  // namespace csipos::io
