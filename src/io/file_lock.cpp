// SPDX-License-Identifier: MIT
#include "csipos/io/file_lock.h"

#include "csipos/core/error.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace csipos::io {

int lock_file(const std::filesystem::path& lock, const std::filesystem::path& target) {
  for (int attempt = 0; attempt < 100; ++attempt) {
    const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
    if (fd < 0) raise("cannot create '{}': {}", lock.string(), std::strerror(errno));
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      ::close(fd);
      raise("another csipos run is writing '{}' (it holds '{}')", target.string(), lock.string());
    }
    struct stat held{}, there{};
    if (::fstat(fd, &held) == 0 && ::lstat(lock.c_str(), &there) == 0 && held.st_dev == there.st_dev &&
        held.st_ino == there.st_ino) {
      return fd;
    }
    ::close(fd);
  }
  raise("cannot lock '{}': it is replaced as fast as it is made", lock.string());
}

output_lock::output_lock(const std::filesystem::path& output)
    : lock_((output.has_parent_path() ? output.parent_path() : std::filesystem::path(".")) / fmt::format(".{}.lock", output.filename().string())),
      fd_(lock_file(lock_, output)) {}

output_lock::~output_lock() {
  ::unlink(lock_.c_str());  // before the unlock: a run that waits for it finds it gone (lock_file)
  ::close(fd_);
}

}  // namespace csipos::io
