// SPDX-License-Identifier: MIT
#include "csipos/io/output_path.h"

#include "csipos/core/error.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace csipos::io {

void check_output_path(const std::filesystem::path& output, std::span<const std::filesystem::path> inputs) {
  namespace fs = std::filesystem;
  if (output.empty()) raise("an output file name is empty");
  std::error_code ec;
  for (const auto& in : inputs) {
    if (fs::exists(output, ec) && fs::exists(in, ec) && fs::equivalent(output, in, ec)) {
      raise("'{}' is also an input ('{}'); write the output to another file", output.string(), in.string());
    }
  }
  if (fs::is_directory(output, ec)) raise("'{}' is a directory; name a file to write", output.string());
  // The output is written beside itself and renamed over: that would replace a link (and leave
  // its target stale) or a device or pipe (and never write to it).
  if (fs::is_symlink(fs::symlink_status(output, ec))) {
    raise("'{}' is a symbolic link (to '{}'); name the file to write itself", output.string(), fs::read_symlink(output, ec).string());
  }
  if (fs::exists(fs::symlink_status(output, ec)) && !fs::is_regular_file(fs::symlink_status(output, ec))) {
    raise("'{}' is not a regular file (a device, pipe or socket); name a file to write", output.string());
  }
  const auto dir = output.has_parent_path() ? output.parent_path() : fs::path(".");
  if (!fs::is_directory(dir, ec)) raise("cannot write '{}': directory '{}' does not exist", output.string(), dir.string());
  if (::access(dir.c_str(), W_OK) != 0) raise("cannot write '{}': directory '{}' is not writable", output.string(), dir.string());
  // What access() cannot tell (a read-only or special file system, /proc): a file created there
  // and removed again, as the real output's temporary file will be.
  const auto probe = fs::path(output.string() + fmt::format(".probe-{}", ::getpid()));
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) raise("cannot write '{}': {}", output.string(), std::strerror(errno));
  ::close(fd);
  ::unlink(probe.c_str());
}

}  // namespace csipos::io
