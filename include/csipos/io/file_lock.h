// SPDX-License-Identifier: MIT
// An exclusive lock beside an output a run writes for long: a report directory being built
// (staged_directory.h) or the fusion service's --positions-out. A second run naming the same
// output is refused at start instead of one silently replacing the other's result at exit.
#pragma once

#include <filesystem>

namespace csipos::io {

/// Opens (creating) and flock()s `lock`, the lock file of `target`; returns its descriptor.
/// Throws csipos::error "another csipos run is writing '<target>' (it holds '<lock>')". The
/// lock counts only on the file still at that path once locked: a run that opened it just before
/// its holder removed it has locked a removed file, and tries again.
int lock_file(const std::filesystem::path& lock, const std::filesystem::path& target);

/// The lock of one output file: ".<name>.lock" beside it, held for the object's life and removed
/// (before the unlock) when it ends.
class output_lock {
 public:
  explicit output_lock(const std::filesystem::path& output);
  ~output_lock();
  output_lock(const output_lock&) = delete;
  output_lock& operator=(const output_lock&) = delete;

 private:
  std::filesystem::path lock_;
  int fd_ = -1;
};

}  // namespace csipos::io
