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

// A report as a run leaves it: written through a staged directory, so it has its manifest.
void make_report(const fs::path& target, const std::string& text) {
  staged_directory out(target, "experiment", {});
  std::filesystem::create_directories(out.staging() / "plots");
  std::ofstream(out.staging() / "results.json") << text;
  std::ofstream(out.staging() / "plots" / "a.png") << text;
  out.commit();
}

TEST_F(staged_directory_test, commit_replaces_the_old_report_whole) {
  const auto target = root_ / "report";
  make_report(target, "old");
  write(target / "plots" / "a.png", "old plot");
  {
    staged_directory out(target, "experiment", {});
    EXPECT_EQ(out.staging().parent_path(), root_);
    write(out.staging() / "results.json", "new");
    EXPECT_EQ(read(target / "results.json"), "old");  // untouched until commit
    out.commit();
    EXPECT_EQ(out.final_path("results.json"), target / "results.json");
  }
  EXPECT_EQ(read(target / "results.json"), "new");
  EXPECT_FALSE(fs::exists(target / "plots" / "a.png"));  // nothing of the old run is mixed in
  EXPECT_EQ(read(target / staged_directory::manifest_name), "csipos-report 1 experiment\nresults.json\n");
  EXPECT_FALSE(fs::exists(root_ / ".report.partial"));
}

TEST_F(staged_directory_test, another_commands_output_is_not_replaced) {
  const auto target = root_ / "report";
  make_report(target, "experiment's");
  EXPECT_THAT([&] { staged_directory(target, "export-nexmon", {}); },
              testing::ThrowsMessage<error>(HasSubstr("holds the output of 'csipos experiment'; 'csipos export-nexmon' would replace it")));
  EXPECT_EQ(read(target / "results.json"), "experiment's");
  // A manifest of a csipos that did not record its writer: any command may replace it, as before.
  write(target / staged_directory::manifest_name, "csipos-report 1\nresults.json\nplots/\nplots/a.png\n");
  staged_directory out(target, "export-nexmon", {});
  out.commit();
  EXPECT_EQ(read(target / staged_directory::manifest_name), "csipos-report 1 export-nexmon\n");
}

TEST_F(staged_directory_test, a_failed_run_leaves_the_target_as_it_was) {
  const auto target = root_ / "report";
  make_report(target, "old");
  try {
    staged_directory out(target, "experiment", {});
    write(out.staging() / "results.json", "half");
    throw std::runtime_error("training failed");
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(read(target / "results.json"), "old");
  EXPECT_FALSE(fs::exists(root_ / ".report.partial"));
}

TEST_F(staged_directory_test, a_new_target_is_created_and_a_killed_runs_staging_is_cleared) {
  const auto target = root_ / "new";
  write(root_ / ".new.partial" / "junk", "from a killed run");
  staged_directory out(target, "experiment", {});
  EXPECT_FALSE(fs::exists(out.staging() / "junk"));
  write(out.staging() / "results.json", "new");
  out.commit();
  EXPECT_EQ(read(target / "results.json"), "new");
}

TEST_F(staged_directory_test, refuses_a_directory_holding_anything_no_run_wrote) {
  // Someone else's results.json, a user's notes added to a real report: both would be lost.
  write(root_ / "proj" / "results.json", "another tool");
  write(root_ / "proj" / "thesis.tex", "years of work");
  EXPECT_THAT([&] { staged_directory(root_ / "proj", "experiment", {}); },
              testing::ThrowsMessage<error>(HasSubstr("which no csipos report wrote")));
  make_report(root_ / "report", "r");
  write(root_ / "report" / "plots" / "notes.txt", "my notes");
  EXPECT_THAT([&] { staged_directory(root_ / "report", "experiment", {}); },
              testing::ThrowsMessage<error>(HasSubstr("holds 'plots/notes.txt'")));
  EXPECT_EQ(read(root_ / "report" / "plots" / "notes.txt"), "my notes");
  // A report of an earlier version (no manifest) may be replaced when it holds only what such a
  // report holds.
  write(root_ / "old" / "results.json", "r");
  write(root_ / "old" / "config.json", "c");
  write(root_ / "old" / "plots" / "cdf-x.png", "p");
  const std::string legacy[] = {"results.json", "config.json", "plots/", "plots/*.png"};
  staged_directory(root_ / "old", "experiment", {}, legacy);
  write(root_ / "old" / "plots" / "sub" / "x.png", "p");  // '*' does not cross directories
  EXPECT_THAT([&] { staged_directory(root_ / "old", "experiment", {}, legacy); },
              testing::ThrowsMessage<error>(HasSubstr("holds 'plots/sub/'")));
  // A link or an empty directory the user made is theirs too.
  make_report(root_ / "r2", "r");
  fs::create_directory_symlink(root_, root_ / "r2" / "mydata");
  EXPECT_THAT([&] { staged_directory(root_ / "r2", "experiment", {}); }, testing::ThrowsMessage<error>(HasSubstr("holds 'mydata'")));
  fs::remove(root_ / "r2" / "mydata");
  fs::create_directories(root_ / "r2" / "emptydir");
  EXPECT_THAT([&] { staged_directory(root_ / "r2", "experiment", {}); }, testing::ThrowsMessage<error>(HasSubstr("holds 'emptydir/'")));
  // An empty target holds nothing to lose.
  fs::create_directories(root_ / "empty");
  staged_directory(root_ / "empty", "experiment", {});
}

TEST_F(staged_directory_test, a_file_put_into_the_target_during_the_run_is_kept) {
  make_report(root_ / "report", "old");
  {
    staged_directory out(root_ / "report", "experiment", {});
    write(out.staging() / "results.json", "new");
    write(root_ / "report" / "notes.txt", "written while the run trained");
    EXPECT_THAT([&] { out.commit(); }, testing::ThrowsMessage<error>(HasSubstr("the finished report is kept in")));
  }
  EXPECT_EQ(read(root_ / "report" / "notes.txt"), "written while the run trained");
  EXPECT_EQ(read(root_ / ".report.partial" / "results.json"), "new");  // the finished report, kept
  // The next run does not clear a finished report: it refuses until it has been moved.
  fs::remove(root_ / "report" / "notes.txt");
  EXPECT_THAT([&] { staged_directory(root_ / "report", "experiment", {}); },
              testing::ThrowsMessage<error>(HasSubstr("holds a finished report that an earlier run could not swap in")));
}

TEST_F(staged_directory_test, refuses_protected_and_dangling_targets) {
  make_report(root_ / "report", "r");
  fs::create_symlink(root_ / "nowhere", root_ / "dangling");
  EXPECT_THAT([&] { staged_directory(root_ / "dangling", "experiment", {}); }, testing::ThrowsMessage<error>(HasSubstr("a link to nothing")));
  if (::geteuid() != 0) {  // root may write anywhere
    fs::permissions(root_ / "report", fs::perms::owner_read | fs::perms::owner_exec);
    EXPECT_THAT([&] { staged_directory(root_ / "report", "experiment", {}); }, testing::ThrowsMessage<error>(HasSubstr("is not writable")));
    fs::permissions(root_ / "report", fs::perms::owner_all);
  }
  // An input inside the staging directory a killed run left is refused too: clearing it would delete the input.
  write(root_ / ".report.partial" / "data" / "train.h5", "d");
  const fs::path inputs[] = {root_ / ".report.partial" / "data" / "train.h5"};
  EXPECT_THAT([&] { staged_directory(root_ / "report", "experiment", inputs); }, testing::ThrowsMessage<error>(HasSubstr("lies inside")));
}

TEST_F(staged_directory_test, refuses_what_it_cannot_replace_safely) {
  make_report(root_ / "report", "r");
  write(root_ / "report" / "data" / "train.h5", "data");
  EXPECT_THAT([&] { staged_directory(root_ / "report", "experiment", {}); }, testing::ThrowsMessage<error>(HasSubstr("holds 'data/'")));
  fs::remove_all(root_ / "report" / "data");
  write(root_ / "input.h5", "data");
  fs::create_symlink(root_ / "input.h5", root_ / "report" / "link.h5");
  EXPECT_THAT([&] { staged_directory(root_ / "report", "experiment", {}); }, testing::ThrowsMessage<error>(HasSubstr("holds 'link.h5'")));
  fs::remove(root_ / "report" / "link.h5");
  {  // a report whose run simulated its data: the data is the report's, and may not be an input
    staged_directory out(root_ / "report", "experiment", {});
    write(out.staging() / "data" / "train.h5", "data");
    out.commit();
  }
  const fs::path inputs[] = {root_ / "report" / "data" / "train.h5"};
  EXPECT_THAT([&] { staged_directory(root_ / "report/", "experiment", inputs); }, testing::ThrowsMessage<error>(HasSubstr("lies inside")));
  write(root_ / "file", "x");
  EXPECT_THAT([&] { staged_directory(root_ / "file", "experiment", {}); },
              testing::ThrowsMessage<error>(HasSubstr("exists and is not a directory")));
  EXPECT_THAT([&] { staged_directory(root_ / "missing" / "report", "experiment", {}); },
              testing::ThrowsMessage<error>(HasSubstr("does not exist")));
  // The current directory, or a directory above it: replacing it would pull the floor away.
  const auto cwd = fs::current_path();
  fs::current_path(root_ / "report" / "data");
  EXPECT_THAT([&] { staged_directory(root_ / "report", "experiment", {}); },
              testing::ThrowsMessage<error>(HasSubstr("is the current directory or holds it")));
  EXPECT_THAT([&] { staged_directory(".", "experiment", {}); }, testing::ThrowsMessage<error>(HasSubstr("current directory")));
  fs::current_path(cwd);
}

TEST_F(staged_directory_test, two_runs_into_one_directory_exclude_each_other) {
  staged_directory first(root_ / "report", "experiment", {});
  EXPECT_THAT([&] { staged_directory(root_ / "report", "experiment", {}); },
              testing::ThrowsMessage<error>(HasSubstr("another csipos run is writing")));
  EXPECT_TRUE(fs::exists(first.staging()));  // the second did not clear the first's staging
}

TEST_F(staged_directory_test, leaves_nothing_beside_the_target) {
  const auto lock = root_ / ".report.lock";
  {
    staged_directory run(root_ / "report", "experiment", {});
    EXPECT_TRUE(fs::exists(lock));
    write(run.staging() / "results.json", "{}");
    run.commit();
  }
  {
    staged_directory abandoned(root_ / "report", "experiment", {});  // ends without commit()
  }
  EXPECT_THAT([&] { staged_directory(root_ / "report" / "results.json", "experiment", {}); }, testing::Throws<error>());
  std::vector<std::string> beside;
  for (const auto& entry : fs::directory_iterator(root_)) beside.push_back(entry.path().filename().string());
  EXPECT_THAT(beside, testing::ElementsAre("report"));
}

}  // namespace
}  // namespace csipos::io
