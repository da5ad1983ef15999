// SPDX-License-Identifier: MIT
// A directory of outputs (an experiment's report) replaced as a whole: the new contents are
// built in a staging directory beside the target, ".<name>.partial", and swapped in only when
// complete (renameat2 RENAME_EXCHANGE, so the target never stands half old and half new), then
// the old contents are removed. A failure or an interruption leaves the target as it was. A
// staging directory left by a killed run is removed by the next run on the same target.
#pragma once

#include <filesystem>
#include <span>

namespace csipos::io {

class staged_directory {
 public:
  /// Checks `target` before any work and creates the staging directory. Throws csipos::error
  /// when `target` exists and is not a directory, is a non-empty directory without `marker`
  /// (a file every earlier run wrote: replacing it would delete someone's files), contains one
  /// of `inputs`, or its parent is missing or not writable.
  staged_directory(const std::filesystem::path& target, const char* marker, std::span<const std::filesystem::path> inputs);
  staged_directory(const staged_directory&) = delete;
  staged_directory& operator=(const staged_directory&) = delete;
  /// Removes the staging directory unless commit() succeeded.
  ~staged_directory();

  /// Where to write.
  const std::filesystem::path& staging() const { return staging_; }
  /// The final place of `staging() / relative`.
  std::filesystem::path final_path(const std::filesystem::path& relative) const { return target_ / relative; }
  /// Swaps the staging directory in for the target and removes the old contents.
  void commit();

 private:
  std::filesystem::path target_, staging_;
  bool committed_ = false;
};

}  // namespace csipos::io
