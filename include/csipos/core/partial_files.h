// SPDX-License-Identifier: MIT
// Temporary outputs (`<name>.partial`) that an interrupted command must not leave behind. Each
// writer registers its partial file for as long as it exists. Once install_partial_cleanup()
// has run, SIGINT, SIGTERM and SIGHUP (unless ignored at start) unlink every registered file,
// then end the process as the signal would have (the default action, re-raised), so the shell
// still sees "killed by SIGINT".
#pragma once

#include <filesystem>

namespace csipos {

/// Renames a finished `partial` to `path`. If the rename fails, removes `partial` and throws
/// csipos::error "cannot write '<path>': rename failed: <why>".
void rename_into_place(const std::filesystem::path& partial, const std::filesystem::path& path);

/// Installs the SIGINT/SIGTERM handler once per process; later calls do nothing.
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
