// SPDX-License-Identifier: MIT
#include "csipos/core/partial_files.h"

#include "csipos/core/error.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fstream>
#include <iterator>

namespace csipos {
namespace {

namespace fs = std::filesystem;

class rename_into_place_test : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("csipos-partial-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }
  static std::string read(const fs::path& p) {
    std::ifstream in(p);
    return {std::istreambuf_iterator<char>(in), {}};
  }
  static ino_t inode(const fs::path& p) {
    struct stat st {};
    return ::lstat(p.c_str(), &st) == 0 ? st.st_ino : 0;
  }

  fs::path dir_;
};

// Both modes: a file in the way is replaced by the partial file itself, and nothing is left.
class rename_into_place_modes : public rename_into_place_test, public testing::WithParamInterface<replace_mode> {};

TEST_P(rename_into_place_modes, a_new_name_receives_the_partial_file) {
  write(dir_ / "out.partial", "new");
  rename_into_place(dir_ / "out.partial", dir_ / "out", GetParam());
  EXPECT_EQ(read(dir_ / "out"), "new");
  EXPECT_FALSE(fs::exists(dir_ / "out.partial"));
}

TEST_P(rename_into_place_modes, an_existing_file_is_replaced_by_the_partial_file_itself_and_nothing_is_left) {
  write(dir_ / "out", "old contents");
  write(dir_ / "out.partial", "new");
  const auto written = inode(dir_ / "out.partial");
  rename_into_place(dir_ / "out.partial", dir_ / "out", GetParam());
  EXPECT_EQ(read(dir_ / "out"), "new");
  EXPECT_EQ(inode(dir_ / "out"), written);  // moved, not copied
  EXPECT_FALSE(fs::exists(dir_ / "out.partial"));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 1);
}

TEST_P(rename_into_place_modes, a_link_in_the_way_is_replaced_and_its_target_kept) {
  write(dir_ / "target", "kept");
  fs::create_symlink(dir_ / "target", dir_ / "out");
  write(dir_ / "out.partial", "new");
  rename_into_place(dir_ / "out.partial", dir_ / "out", GetParam());
  EXPECT_FALSE(fs::is_symlink(dir_ / "out"));
  EXPECT_EQ(read(dir_ / "out"), "new");
  EXPECT_EQ(read(dir_ / "target"), "kept");
}

TEST_P(rename_into_place_modes, a_directory_in_the_way_is_an_error_and_removes_the_partial_file) {
  fs::create_directories(dir_ / "out" / "inside");
  write(dir_ / "out.partial", "new");
  EXPECT_THAT([&] { rename_into_place(dir_ / "out.partial", dir_ / "out", GetParam()); },
              testing::ThrowsMessage<error>(testing::HasSubstr("rename failed")));
  EXPECT_TRUE(fs::is_directory(dir_ / "out" / "inside"));
  EXPECT_FALSE(fs::exists(dir_ / "out.partial"));
}

INSTANTIATE_TEST_SUITE_P(keep_one_and_unflushed, rename_into_place_modes,
                         testing::Values(replace_mode::keep_one, replace_mode::unflushed));

}  // namespace
}  // namespace csipos
