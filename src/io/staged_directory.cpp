// SPDX-License-Identifier: MIT
#include "csipos/io/staged_directory.h"

#include "csipos/io/file_lock.h"

#include "csipos/core/check.h"
#include "csipos/core/error.h"

#include <fcntl.h>
#include <fnmatch.h>
#include <stdio.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>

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

// `name` matches the shell pattern `pattern`, where '*' does not cross a '/'.
bool matches(const std::string& name, const std::string& pattern) {
  return ::fnmatch(pattern.c_str(), name.c_str(), FNM_PATHNAME | FNM_PERIOD) == 0;
}

// Every entry below `dir`, relative to it, in order: files as they are, directories with a
// trailing '/'. Symbolic links are entries of their own, never followed.
std::vector<std::string> entries_below(const fs::path& dir) {
  std::vector<std::string> out;
  for (auto it = fs::recursive_directory_iterator(dir); it != fs::recursive_directory_iterator(); ++it) {
    const auto rel = it->path().lexically_relative(dir).string();
    out.push_back(it->symlink_status().type() == fs::file_type::directory ? rel + "/" : rel);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// What a manifest says: the command that wrote the directory and the entries it wrote.
struct manifest_contents {
  /// Whether `dir` has one (a regular file, at most 16 MB: a link or a device in its place is none).
  bool present = false;
  /// The writing command ("experiment"); empty in manifests of csipos before it was recorded.
  std::string writer;
  std::set<std::string> entries;
};

manifest_contents manifest_of(const fs::path& dir) {
  manifest_contents m;
  const auto path = dir / staged_directory::manifest_name;
  std::error_code ec;
  const auto status = fs::symlink_status(path, ec);
  if (ec || status.type() != fs::file_type::regular || fs::file_size(path, ec) >= (16u << 20)) return m;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::istringstream header(line);
  std::string magic, version;
  header >> magic >> version >> m.writer;
  if (magic != "csipos-report") return m;
  m.present = true;
  while (std::getline(in, line)) m.entries.insert(line);
  return m;
}

// The first entry below `dir` that no earlier run wrote, or "". Without a manifest, `legacy`
// lists what a report of an earlier csipos may hold (the caller decides whether `dir` is one).
std::string foreign_entry(const fs::path& dir, std::span<const std::string> legacy) {
  const auto written = manifest_of(dir);
  for (const auto& e : entries_below(dir)) {
    if (e == staged_directory::manifest_name || written.entries.count(e) != 0) continue;
    if (!written.present && std::any_of(legacy.begin(), legacy.end(), [&](const std::string& p) { return matches(e, p); })) {
      continue;
    }
    return e;
  }
  return "";
}

// Removes `dir` (write permission restored first: a report made read-only is still ours to
// remove); throws csipos::error naming what could not be removed.
void remove_tree(const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(dir, ec))) return;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (it->symlink_status().type() == fs::file_type::directory) fs::permissions(it->path(), fs::perms::owner_all, fs::perm_options::add, ec);
  }
  fs::permissions(dir, fs::perms::owner_all, fs::perm_options::add, ec);
  fs::remove_all(dir, ec);
  if (ec) raise("cannot remove '{}': {}", dir.string(), ec.message());
}

std::string hidden_name(const fs::path& target, const char* suffix) {
  std::string name = ".";  // built piecewise: GCC 12 warns falsely (-Wrestrict) on "." + string
  name += target.filename().string();
  name += suffix;
  return name;
}

}  // namespace

staged_directory::staged_directory(const fs::path& target, std::string_view writer, std::span<const fs::path> inputs,
                                   std::span<const std::string> legacy)
    : writer_(writer), legacy_(legacy.begin(), legacy.end()) {
  CSIPOS_CHECK(!writer_.empty() && writer_.find_first_of(" \n") == std::string::npos);
  if (target.empty()) raise("an output directory name is empty");
  std::error_code ec;
  if (fs::is_symlink(fs::symlink_status(target, ec)) && !fs::exists(target, ec)) {
    raise("'{}' is a link to nothing; name a directory for the report", target.string());
  }
  target_ = fs::weakly_canonical(fs::absolute(target), ec);
  if (ec) target_ = fs::absolute(target).lexically_normal();
  if (!target_.has_filename()) target_ = target_.parent_path();
  const auto parent = target_.parent_path();
  if (target_ == parent) raise("'{}' is the root directory; name a directory for the report", target.string());
  if (!fs::is_directory(parent, ec)) raise("cannot write '{}': directory '{}' does not exist", target.string(), parent.string());
  if (::access(parent.c_str(), W_OK) != 0) {
    raise("cannot write '{}': directory '{}' is not writable", target.string(), parent.string());
  }
  staging_ = parent / hidden_name(target_, ".partial");
  old_ = parent / hidden_name(target_, ".old");
  const auto cwd = fs::weakly_canonical(fs::current_path(ec), ec);
  for (const auto& replaced : {target_, staging_, old_}) {
    if (inside(cwd, replaced)) {
      raise("'{}' is the current directory or holds it; it would be replaced - name a directory below it",
            replaced.string());
    }
    for (const auto& in : inputs) {
      if (!fs::exists(in, ec)) continue;  // the reader names a missing input
      if (inside(fs::weakly_canonical(fs::absolute(in), ec), replaced)) {
        raise("'{}' lies inside '{}', which is replaced as a whole; move it or write to another directory", in.string(),
              replaced.string());
      }
    }
  }
  lock_ = parent / hidden_name(target_, ".lock");
  lock_fd_ = lock_file(lock_, target);
  lock_registration_.emplace(lock_);
  try {  // the lock is released when the constructor fails (no destructor runs then)
    check_target();
    // What an earlier run left beside the target: a killed run's staging directory is removed; a
    // finished report that a failed swap kept (it has its manifest) is not ours to remove.
    for (const auto& leftover : {staging_, old_}) {
      if (fs::exists(fs::symlink_status(leftover, ec)) && manifest_of(leftover).present) {
        raise("'{}' holds a finished report that an earlier run could not swap in; move it away first", leftover.string());
      }
    }
    remove_tree(staging_);
    if (!fs::create_directory(staging_, ec)) {
      raise("cannot create '{}': {}", staging_.string(), ec ? ec.message() : std::string("it already exists"));
    }
    staging_registration_.emplace(staging_);
  } catch (...) {
    release_lock();
    throw;
  }
}

void staged_directory::check_target() const {
  std::error_code ec;
  if (!fs::exists(target_, ec)) return;
  if (!fs::is_directory(target_, ec)) raise("'{}' exists and is not a directory", target_.string());
  if (::access(target_.c_str(), W_OK) != 0) {
    raise("'{}' is not writable (a protected report?); make it writable or choose a new directory", target_.string());
  }
  struct stat self{}, up{};
  if (::stat(target_.c_str(), &self) == 0 && ::stat(target_.parent_path().c_str(), &up) == 0 && self.st_dev != up.st_dev) {
    raise("'{}' is a mount point, which cannot be replaced; name a directory inside it", target_.string());
  }
  // Another command's output is not this one's to replace (an experiment's report named as
  // export-nexmon's --out-dir, or the other way round).
  if (const auto earlier = manifest_of(target_); !earlier.writer.empty() && earlier.writer != writer_) {
    raise("'{}' holds the output of 'csipos {}'; 'csipos {}' would replace it - choose another directory", target_.string(),
          earlier.writer, writer_);
  }
  if (const auto foreign = foreign_entry(target_, legacy_); !foreign.empty()) {
    raise("'{}' holds '{}', which no csipos report wrote; the directory would be replaced - move it or choose a new "
          "directory",
          target_.string(), foreign);
  }
}

staged_directory::~staged_directory() {
  if (!keep_staging_) {
    try {
      remove_tree(staging_);
    } catch (const error&) {
      // Nothing to report from a destructor; the next run clears it.
    }
  }
  release_lock();
}

void staged_directory::release_lock() {
  if (lock_fd_ < 0) return;
  lock_registration_.reset();  // first: a handler must never unlink a lock another run made since
  ::unlink(lock_.c_str());  // before the unlock: a run that waits for it finds it gone (lock_file)
  ::close(lock_fd_);
  lock_fd_ = -1;
}

void staged_directory::commit() {
  keep_staging_ = true;  // from here on, a failure keeps the finished report where the error says
  staging_registration_.reset();  // and so does a signal: the report is finished
  std::error_code ec;
  {
    std::ofstream manifest(staging_ / manifest_name);
    manifest << "csipos-report 1 " << writer_ << '\n';
    for (const auto& e : entries_below(staging_)) {
      if (e != manifest_name) manifest << e << '\n';
    }
    if (!manifest) raise("cannot write '{}'; the finished report is kept in '{}'", (staging_ / manifest_name).string(), staging_.string());
  }
  const auto kept = [&](const char* what) {
    raise("cannot replace '{}' ({}: {}); the finished report is kept in '{}'", target_.string(), what, std::strerror(errno),
          staging_.string());
  };
  // Checked again: the run took minutes, and a file put into the target meanwhile is not ours.
  try {
    check_target();
  } catch (const error& e) {
    raise("{}; the finished report is kept in '{}'", e.what(), staging_.string());
  }
  if (!fs::exists(target_, ec)) {
    if (::rename(staging_.c_str(), target_.c_str()) != 0) kept("rename");
    return;
  }
  const auto mode = fs::status(target_, ec).permissions();
  if (!ec) fs::permissions(staging_, mode, ec);  // keep the directory's mode
  // One atomic exchange: the target is the old report or the new one, never a mixture. The old
  // one then steps aside to .<name>.old before it is removed, so a crash in between leaves no
  // old report where a finished one is expected.
  if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE) == 0) {
    if (::rename(staging_.c_str(), old_.c_str()) != 0) raise("cannot rename '{}': {}", staging_.string(), std::strerror(errno));
  } else {
    if (errno != EINVAL && errno != ENOSYS) kept("exchange");
    // A file system without the exchange (NFS, older ZFS): the old report steps aside first.
    if (::rename(target_.c_str(), old_.c_str()) != 0) kept("rename");
    if (::rename(staging_.c_str(), target_.c_str()) != 0) {
      const int saved = errno;
      if (::rename(old_.c_str(), target_.c_str()) != 0) {
        raise("cannot replace '{}' ({}); the old report is in '{}', the new one in '{}'", target_.string(), std::strerror(saved),
              old_.string(), staging_.string());
      }
      errno = saved;
      kept("rename");
    }
  }
  // Anything foreign in the old contents (put there between the check and the swap) stays.
  if (const auto foreign = foreign_entry(old_, legacy_); !foreign.empty()) {
    raise("the report is in place, but the old contents held '{}', which no csipos report wrote; they are kept in '{}'", foreign,
          old_.string());
  }
  remove_tree(old_);
}

}  // namespace csipos::io
