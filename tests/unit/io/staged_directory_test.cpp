// SPDX-License-Identifier: MIT
// A staged directory replaces its target whole or not at all, and refuses a target it would
// destroy someone's files in.
#include "csipos/io/staged_directory.h"
#include "csipos/core/error.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <fstream>

namespace csipos::io {
namespace {

namespace fs = std::filesystem;
using testing::HasSubstr;

class staged_directory_test : public testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("csipos-staged-" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }

  static void write(const fs::path& p, const std::string& text) {
    fs::create_directories(p.parent_path());
    std::ofstream(p) << text;
  }
  static std::string read(const fs::path& p) {
    std::ifstream in(p);
    return {std::istreambuf_iterator<char>(in), {}};
  }

  fs::path root_;
};

TEST_F(staged_directory_test, commit_replaces_the_old_report_whole) {
  const auto target = root_ / "report";
  write(target / "results.json", "old");
  write(target / "plots" / "stale.png", "old plot");
  {
    staged_directory out(target, "results.json", {});
    EXPECT_EQ(out.staging().parent_path(), root_);
    write(out.staging() / "results.json", "new");
    EXPECT_EQ(read(target / "results.json"), "old");  // untouched until commit
    out.commit();
    EXPECT_EQ(out.final_path("results.json"), target / "results.json");
  }
  EXPECT_EQ(read(target / "results.json"), "new");
  EXPECT_FALSE(fs::exists(target / "plots" / "stale.png"));  // nothing of the old run is mixed in
  EXPECT_EQ(std::distance(fs::directory_iterator(root_), fs::directory_iterator{}), 1);  // no staging left
}

TEST_F(staged_directory_test, a_failed_run_leaves_the_target_as_it_was) {
  const auto target = root_ / "report";
  write(target / "results.json", "old");
  try {
    staged_directory out(target, "results.json", {});
    write(out.staging() / "results.json", "half");
    throw std::runtime_error("training failed");
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(read(target / "results.json"), "old");
  EXPECT_EQ(std::distance(fs::directory_iterator(root_), fs::directory_iterator{}), 1);
}

TEST_F(staged_directory_test, a_new_target_is_created_and_a_killed_runs_staging_is_cleared) {
  const auto target = root_ / "new";
  write(root_ / ".new.partial" / "junk", "from a killed run");
  staged_directory out(target, "results.json", {});
  EXPECT_FALSE(fs::exists(out.staging() / "junk"));
  write(out.staging() / "results.json", "new");
  out.commit();
  EXPECT_EQ(read(target / "results.json"), "new");
}

TEST_F(staged_directory_test, refuses_what_it_would_destroy) {
  write(root_ / "home" / "thesis.tex", "years of work");
  EXPECT_THAT([&] { staged_directory(root_ / "home", "results.json", {}); },
              testing::ThrowsMessage<error>(HasSubstr("holds files that are not a csipos report (no results.json)")));
  EXPECT_EQ(read(root_ / "home" / "thesis.tex"), "years of work");
  write(root_ / "report" / "results.json", "old");
  write(root_ / "report" / "data" / "train.h5", "data");
  const fs::path inputs[] = {root_ / "report" / "data" / "train.h5"};
  EXPECT_THAT([&] { staged_directory(root_ / "report/", "results.json", inputs); },
              testing::ThrowsMessage<error>(HasSubstr("lies inside")));
  write(root_ / "file", "x");
  EXPECT_THAT([&] { staged_directory(root_ / "file", "results.json", {}); },
              testing::ThrowsMessage<error>(HasSubstr("exists and is not a directory")));
  EXPECT_THAT([&] { staged_directory(root_ / "missing" / "report", "results.json", {}); },
              testing::ThrowsMessage<error>(HasSubstr("does not exist")));
  // An empty directory is fine: nothing to lose.
  fs::create_directories(root_ / "empty");
  staged_directory ok(root_ / "empty", "results.json", {});
}

}  // namespace
}  // namespace csipos::io
