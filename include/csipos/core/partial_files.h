// SPDX-License-Identifier: MIT
// Temporary outputs (`<name>.partial`) that an interrupted command must not leave behind. Each
// writer registers its partial file for as long as it exists. Once install_partial_cleanup()
// has run, SIGINT, SIGTERM, SIGHUP and SIGPIPE (unless ignored at start) unlink every registered
// file (a registered directory is removed with everything in it), then end the process as the signal would have (the default action, re-raised), so the
// shell still sees "killed by SIGINT" (SIGPIPE also says so on stderr: stdout's reader left).
#pragma once

#include <filesystem>

namespace csipos {

/// How rename_into_place replaces a file already at the path.
enum class replace_mode {
  /// rename(2) over it. On ext4 the new file's data is written out first (its auto_da_alloc
  /// heuristic), so a power cut leaves the old file or the new one. For what a rerun cannot
  /// cheaply reproduce: checkpoints, configurations, reports.
  keep_one,
  /// The two names exchanged atomically (renameat2 RENAME_EXCHANGE), then the old file unlinked:
  /// no flush (3-4 ms instead of 52-60 ms for 64 MB on a 2-core VM), but a power cut before the
  /// kernel writes the new file back (within about 30 s) can lose both. For the data files a
  /// rerun reproduces: datasets, features, predictions (docs/safety.md).
  unflushed,
};

/// Renames a finished `partial` to `path`, replacing a file there as `mode` says. If that fails,
/// removes `partial` and throws csipos::error "cannot write '<path>': rename failed: <why>".
void rename_into_place(const std::filesystem::path& partial, const std::filesystem::path& path,
                       replace_mode mode = replace_mode::keep_one);

/// Installs the SIGINT/SIGTERM/SIGHUP/SIGPIPE handler once per process; later calls do nothing.
void install_partial_cleanup();

/// Registers `path` while it lives. The registry holds up to 64 paths of up to 4,095 bytes
/// each; a path beyond that is simply not registered (it is still removed on normal errors).
class partial_registration {
 public:
  explicit partial_registration(const std::filesystem::path& path);
  ~partial_registration();
  partial_registration(const partial_registration&) = delete;
  partial_registration& operator=(const partial_registration&) = delete;

 private:
  int slot_ = -1;
};

}  // namespace csipos
