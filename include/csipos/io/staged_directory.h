// SPDX-License-Identifier: MIT
// A directory of outputs (an experiment's report) replaced as a whole: the new contents are
// built in a staging directory beside the target, ".<name>.partial", and swapped in only when
// complete (renameat2 RENAME_EXCHANGE, so the target never stands half old and half new), then
// the old contents are removed. A failure or an interruption leaves the target as it was.
//
// The target is replaced only when everything in it was written by an earlier run: commit()
// records every file it swaps in, in the manifest ".csipos-report", and a later run refuses a
// target holding anything else (a user's notes, someone else's results.json). A lock file
// ".<name>.lock" beside the target keeps two runs from building into one staging directory; it
// is removed when the run ends, as is the staging directory of a run that did not commit (also
// on SIGINT, SIGTERM, SIGHUP and SIGPIPE).
#pragma once

#include "csipos/core/partial_files.h"

#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

// A finished report is never removed by csipos: a failed swap keeps it in ".<name>.partial"
// (and says so), and a later run refuses to start until it has been moved. The old contents
// step aside to ".<name>.old" before they are removed; the target is checked again for foreign
// files just before the swap, and the old contents once more after it.

namespace csipos::io {

class staged_directory {
 public:
  /// The manifest's name inside the target.
  static constexpr const char* manifest_name = ".csipos-report";

  /// Checks `target` before any work (`writer`, the command writing it, e.g. "experiment": a
  /// target another command wrote is refused), takes the lock and creates the staging directory (a
  /// staging directory a killed run left is removed). Throws csipos::error when `target` exists
  /// and is not a writable directory; holds an entry (file, directory or link) no earlier run
  /// wrote - `legacy` lists, for a target without a manifest that the caller has recognised as
  /// an earlier csipos's report, the relative paths it may hold (shell patterns such
  /// as "plots/*.png", where '*' does not cross a '/'; directories with a trailing '/'); is a mount point, a link to nothing, the current
  /// directory or one of its parents; it, its staging or its old directory contains one of
  /// `inputs`; its parent is missing or not writable; another run holds the lock; or a finished
  /// report that a failed swap kept is in the way.
  staged_directory(const std::filesystem::path& target, std::string_view writer, std::span<const std::filesystem::path> inputs,
                   std::span<const std::string> legacy = {});
  staged_directory(const staged_directory&) = delete;
  staged_directory& operator=(const staged_directory&) = delete;
  /// Removes the staging directory unless commit() was called (a failed commit keeps the
  /// finished contents where its error message says); releases the lock.
  ~staged_directory();

  /// Where to write.
  const std::filesystem::path& staging() const { return staging_; }
  /// The final place of `staging() / relative`.
  std::filesystem::path final_path(const std::filesystem::path& relative) const { return target_ / relative; }
  /// Writes the manifest (every file and directory of the staging directory), checks the target
  /// again, swaps the staging directory in for it and removes the old contents. On failure the
  /// finished report is kept and the error names where.
  void commit();

 private:
  /// The checks on the target that commit() repeats.
  void check_target() const;
  /// Removes the lock file (while still holding it) and releases the lock.
  void release_lock();

  std::filesystem::path target_, staging_, old_, lock_;
  std::string writer_;
  std::vector<std::string> legacy_;
  int lock_fd_ = -1;
  bool keep_staging_ = false;
  // Removed by the signal handler too (core/partial_files.h): SIGTERM mid-run leaves nothing.
  std::optional<partial_registration> lock_registration_, staging_registration_;
};

}  // namespace csipos::io
