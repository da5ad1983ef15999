// SPDX-License-Identifier: MIT
#include "csipos/io/staged_directory.h"

#include "csipos/core/error.h"

#include <fcntl.h>
#include <stdio.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace csipos::io {

namespace fs = std::filesystem;

namespace {

// Whether `path` is `dir` or lies below it (both absolute and normal).
bool inside(const fs::path& path, const fs::path& dir) {
  auto p = path.begin();
  for (auto d = dir.begin(); d != dir.end(); ++d, ++p) {
    if (d->empty()) continue;  // the trailing "" of "a/b/"
    if (p == path.end() || *p != *d) return false;
  }
  return true;
}

}  // namespace

staged_directory::staged_directory(const fs::path& target, const char* marker, std::span<const fs::path> inputs) {
  if (target.empty()) raise("an output directory name is empty");
  std::error_code ec;
  target_ = fs::weakly_canonical(fs::absolute(target), ec);
  if (ec) target_ = fs::absolute(target).lexically_normal();
  if (!target_.has_filename()) target_ = target_.parent_path();
  const auto parent = target_.parent_path();
  if (!fs::is_directory(parent, ec)) raise("cannot write '{}': directory '{}' does not exist", target.string(), parent.string());
  if (::access(parent.c_str(), W_OK) != 0) {
    raise("cannot write '{}': directory '{}' is not writable", target.string(), parent.string());
  }
  if (fs::exists(target_, ec)) {
    if (!fs::is_directory(target_, ec)) raise("'{}' exists and is not a directory", target.string());
    if (!fs::is_empty(target_, ec) && !fs::exists(target_ / marker, ec)) {
      raise("'{}' holds files that are not a csipos report (no {}); it would be replaced - choose a new directory",
            target.string(), marker);
    }
  }
  for (const auto& in : inputs) {
    if (!fs::exists(in, ec)) continue;  // the reader names a missing input
    const auto p = fs::weakly_canonical(fs::absolute(in), ec);
    if (inside(p, target_)) {
      raise("'{}' lies inside '{}', which is replaced as a whole; move it or write to another directory", in.string(),
            target.string());
    }
  }
  std::string name = ".";  // built piecewise: GCC 12 warns falsely (-Wrestrict) on "." + string
  name += target_.filename().string();
  name += ".partial";
  staging_ = parent / name;
  fs::remove_all(staging_, ec);  // what a killed run left
  if (!fs::create_directory(staging_, ec)) raise("cannot create '{}': {}", staging_.string(), ec.message());
}

staged_directory::~staged_directory() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

void staged_directory::commit() {
  std::error_code ec;
  if (fs::exists(target_, ec)) {
    // One atomic exchange: the target is the old report or the new one, never a mixture.
    if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE) != 0) {
      raise("cannot replace '{}' with '{}': {}", target_.string(), staging_.string(), std::strerror(errno));
    }
    fs::remove_all(staging_, ec);  // now the old contents
  } else if (::rename(staging_.c_str(), target_.c_str()) != 0) {
    raise("cannot rename '{}' to '{}': {}", staging_.string(), target_.string(), std::strerror(errno));
  }
  committed_ = true;
}

}  // namespace csipos::io
