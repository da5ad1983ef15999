// SPDX-License-Identifier: MIT
#include "csipos/io/staged_directory.h"

#include "csipos/core/error.h"

#include <fcntl.h>
#include <stdio.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <set>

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

// `name` matches `pattern` with at most one '*' (any run of characters without '/').
bool matches(const std::string& name, const std::string& pattern) {
  const auto star = pattern.find('*');
  if (star == std::string::npos) return name == pattern;
  const auto head = pattern.substr(0, star), tail = pattern.substr(star + 1);
  if (name.size() < head.size() + tail.size()) return false;
  if (name.compare(0, head.size(), head) != 0 || name.compare(name.size() - tail.size(), tail.size(), tail) != 0) return false;
  const auto middle = name.substr(head.size(), name.size() - head.size() - tail.size());
  return middle.find('/') == std::string::npos;
}

// Every file below `dir`, relative to it, in order; directories are implied by their files.
std::vector<std::string> files_below(const fs::path& dir) {
  std::vector<std::string> out;
  for (auto it = fs::recursive_directory_iterator(dir); it != fs::recursive_directory_iterator(); ++it) {
    if (!it->is_directory()) out.push_back(it->path().lexically_relative(dir).string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// The first file below `dir` that no earlier run wrote, or "" (an empty directory holds nothing
// to lose). Without a manifest, `legacy` applies to a report of an earlier csipos, recognised by
// its results.json and config.json.
std::string foreign_entry(const fs::path& dir, std::span<const std::string> legacy) {
  std::set<std::string> written;
  const bool has_manifest = fs::exists(dir / staged_directory::manifest_name);
  if (has_manifest) {
    std::ifstream in(dir / staged_directory::manifest_name);
    std::string line;
    std::getline(in, line);  // the format line
    while (std::getline(in, line)) written.insert(line);
  }
  const bool old_report = !has_manifest && fs::exists(dir / "results.json") && fs::exists(dir / "config.json");
  for (auto it = fs::recursive_directory_iterator(dir); it != fs::recursive_directory_iterator(); ++it) {
    const auto rel = it->path().lexically_relative(dir).string();  // a symlink names itself, not its target
    if (it->is_directory()) continue;
    if (rel == staged_directory::manifest_name || written.count(rel) != 0) continue;
    if (old_report && std::any_of(legacy.begin(), legacy.end(), [&](const std::string& p) { return matches(rel, p); })) {
      continue;
    }
    return rel;
  }
  return "";
}

}  // namespace

staged_directory::staged_directory(const fs::path& target, std::span<const fs::path> inputs, std::span<const std::string> legacy) {
  if (target.empty()) raise("an output directory name is empty");
  std::error_code ec;
  target_ = fs::weakly_canonical(fs::absolute(target), ec);
  if (ec) target_ = fs::absolute(target).lexically_normal();
  if (!target_.has_filename()) target_ = target_.parent_path();
  const auto parent = target_.parent_path();
  if (target_ == parent) raise("'{}' is the root directory; name a directory for the report", target.string());
  if (!fs::is_directory(parent, ec)) raise("cannot write '{}': directory '{}' does not exist", target.string(), parent.string());
  if (::access(parent.c_str(), W_OK) != 0) {
    raise("cannot write '{}': directory '{}' is not writable", target.string(), parent.string());
  }
  if (fs::exists(target_, ec)) {
    if (!fs::is_directory(target_, ec)) raise("'{}' exists and is not a directory", target.string());
    const auto cwd = fs::weakly_canonical(fs::current_path(ec), ec);
    if (inside(cwd, target_)) {
      raise("'{}' is the current directory or holds it; it would be replaced - name a directory below it", target.string());
    }
    struct stat self{}, up{};
    if (::stat(target_.c_str(), &self) == 0 && ::stat(parent.c_str(), &up) == 0 && self.st_dev != up.st_dev) {
      raise("'{}' is a mount point, which cannot be replaced; name a directory inside it", target.string());
    }
    if (const auto foreign = foreign_entry(target_, legacy); !foreign.empty()) {
      raise("'{}' holds '{}', which no csipos report wrote; the directory would be replaced - move it or choose a new "
            "directory",
            target.string(), foreign);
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
  // Names built piecewise: GCC 12 warns falsely (-Wrestrict) on "." + string.
  std::string base = ".";
  base += target_.filename().string();
  const auto lock = parent / (base + ".lock");
  lock_fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_fd_ < 0) raise("cannot create '{}': {}", lock.string(), std::strerror(errno));
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    ::close(lock_fd_);
    lock_fd_ = -1;
    raise("another csipos run is writing '{}' (it holds '{}')", target.string(), lock.string());
  }
  staging_ = parent / (base + ".partial");
  fs::remove_all(staging_, ec);  // what a killed run left
  if (!fs::create_directory(staging_, ec)) raise("cannot create '{}': {}", staging_.string(), ec.message());
}

staged_directory::~staged_directory() {
  std::error_code ec;
  if (!keep_staging_) fs::remove_all(staging_, ec);
  if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the lock; the empty lock file stays for the next run
}

void staged_directory::commit() {
  std::error_code ec;
  {
    std::ofstream manifest(staging_ / manifest_name);
    manifest << "csipos-report 1\n";
    for (const auto& f : files_below(staging_)) {
      if (f != manifest_name) manifest << f << '\n';
    }
    if (!manifest) raise("cannot write '{}'", (staging_ / manifest_name).string());
  }
  const auto kept = [&](const char* what) {
    keep_staging_ = true;
    raise("cannot replace '{}' ({}: {}); the finished report is kept in '{}'", target_.string(), what, std::strerror(errno),
          staging_.string());
  };
  if (!fs::exists(target_, ec)) {
    if (::rename(staging_.c_str(), target_.c_str()) != 0) kept("rename");
    keep_staging_ = true;  // it is the target now
    return;
  }
  fs::permissions(staging_, fs::status(target_, ec).permissions(), ec);  // keep the directory's mode
  // One atomic exchange: the target is the old report or the new one, never a mixture.
  if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE) != 0) {
    if (errno != EINVAL && errno != ENOSYS) kept("exchange");
    // A file system without the exchange (NFS, older ZFS): the old report steps aside first.
    std::string old_name = ".";
    old_name += target_.filename().string();
    const auto old = target_.parent_path() / (old_name + ".old");
    fs::remove_all(old, ec);
    if (::rename(target_.c_str(), old.c_str()) != 0) kept("rename");
    if (::rename(staging_.c_str(), target_.c_str()) != 0) {
      const int saved = errno;
      ::rename(old.c_str(), target_.c_str());  // put the old report back
      errno = saved;
      kept("rename");
    }
    fs::remove_all(old, ec);
    keep_staging_ = true;
    return;
  }
  fs::remove_all(staging_, ec);  // now the old contents
  keep_staging_ = true;
}

}  // namespace csipos::io
