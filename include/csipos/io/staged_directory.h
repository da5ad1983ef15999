// SPDX-License-Identifier: MIT
// A directory of outputs (an experiment's report) replaced as a whole: the new contents are
// built in a staging directory beside the target, ".<name>.partial", and swapped in only when
// complete (renameat2 RENAME_EXCHANGE, so the target never stands half old and half new), then
// the old contents are removed. A failure or an interruption leaves the target as it was.
//
// The target is replaced only when everything in it was written by an earlier run: commit()
// records every file it swaps in, in the manifest ".csipos-report", and a later run refuses a
// target holding anything else (a user's notes, someone else's results.json). A lock file
// ".<name>.lock" beside the target keeps two runs from building into one staging directory.
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace csipos::io {

class staged_directory {
 public:
  /// The manifest's name inside the target.
  static constexpr const char* manifest_name = ".csipos-report";

  /// Checks `target` before any work, takes the lock and creates the staging directory (a
  /// staging directory a killed run left is removed). Throws csipos::error when `target` exists
  /// and is not a directory; holds an entry no earlier run wrote (`legacy` lists the relative
  /// paths a report written before the manifest may hold: "plots/*.png" patterns with one `*`);
  /// is a mount point, the current directory or one of its parents; contains one of `inputs`;
  /// its parent is missing or not writable; or another run holds the lock.
  staged_directory(const std::filesystem::path& target, std::span<const std::filesystem::path> inputs,
                   std::span<const std::string> legacy = {});
  staged_directory(const staged_directory&) = delete;
  staged_directory& operator=(const staged_directory&) = delete;
  /// Removes the staging directory unless commit() succeeded or failed (a failed swap keeps
  /// the finished contents where the error message says); releases the lock.
  ~staged_directory();

  /// Where to write.
  const std::filesystem::path& staging() const { return staging_; }
  /// The final place of `staging() / relative`.
  std::filesystem::path final_path(const std::filesystem::path& relative) const { return target_ / relative; }
  /// Writes the manifest, swaps the staging directory in for the target and removes the old
  /// contents. On failure the staging directory is kept and the error names it.
  void commit();

 private:
  std::filesystem::path target_, staging_;
  int lock_fd_ = -1;
  bool keep_staging_ = false;
};

}  // namespace csipos::io
