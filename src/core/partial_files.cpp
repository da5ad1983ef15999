// SPDX-License-Identifier: MIT
#include "csipos/core/partial_files.h"

#include "csipos/core/error.h"

#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <dirent.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstring>

namespace csipos {
namespace {

// The record getdents64 fills (linux_dirent64 of getdents(2)); glibc declares no type for it.
struct linux_dirent64_view {
  std::uint64_t d_ino;
  std::int64_t d_off;
  unsigned short d_reclen;
  unsigned char d_type;
  char d_name[1];
};

constexpr int max_slots = 64;
constexpr std::size_t max_path = 4096;

// Fixed storage the handler reads without allocating or locking. A writer claims a free slot,
// then writes its path between two increments of `generation` (odd while writing, a seqlock),
// then marks it live. The handler copies a live slot's path and unlinks the copy only if the
// generation did not move meanwhile, so it never acts on a half-written path.
struct slot {
  std::atomic<bool> claimed{false}, live{false};
  std::atomic<unsigned> generation{0};
  std::array<char, max_path> path{};
};
std::array<slot, max_slots> slots;
std::atomic<bool> installed{false};

// Removes the directory `name` (relative to `parent`) and everything below it, with system calls
// only (getdents64, unlinkat): what a signal handler may do. Depth-limited: a staging directory
// holds a report's few levels.
void remove_tree_at(int parent, const char* name, int depth) {
  if (depth > 16) return;
  const int dir = ::openat(parent, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (dir < 0) return;
  alignas(8) char buffer[4096];
  for (;;) {
    const long got = ::syscall(SYS_getdents64, dir, buffer, sizeof buffer);
    if (got <= 0) break;
    for (long at = 0; at < got;) {
      const auto* entry = reinterpret_cast<const struct linux_dirent64_view*>(buffer + at);
      at += entry->d_reclen;
      const char* entry_name = entry->d_name;
      if (entry_name[0] == '.' && (entry_name[1] == '\0' || (entry_name[1] == '.' && entry_name[2] == '\0'))) continue;
      if (entry->d_type == DT_DIR || (::unlinkat(dir, entry_name, 0) != 0 && errno == EISDIR)) {
        remove_tree_at(dir, entry_name, depth + 1);
      }
    }
  }
  ::close(dir);
  ::unlinkat(parent, name, AT_REMOVEDIR);
}

extern "C" void remove_partials_and_reraise(int signal_number) {
  char copy[max_path];
  bool removed = false;
  for (auto& s : slots) {
    const unsigned before = s.generation.load();
    if (before % 2 != 0 || !s.live.load()) continue;
    for (std::size_t i = 0; i < max_path; ++i) copy[i] = s.path[i];  // a plain loop: nothing unsafe in a handler
    copy[max_path - 1] = '\0';
    if (s.generation.load() == before && s.live.load()) {
      removed = true;
      if (::unlink(copy) != 0 && errno == EISDIR) remove_tree_at(AT_FDCWD, copy, 0);  // a staging directory (io/staged_directory.h)
    }
  }
  // The reader of stdout went away (`csipos ... | head`): say why it stopped, and whether
  // anything was lost - a command whose files were complete only lost its last lines.
  if (signal_number == SIGPIPE) {
    static constexpr char unfinished[] = "csipos: output pipe closed (SIGPIPE): stopped; unfinished output files removed\n";
    static constexpr char complete[] = "csipos: output pipe closed (SIGPIPE): stopped; no output file was unfinished (those written are complete)\n";
    [[maybe_unused]] const auto n = removed ? ::write(STDERR_FILENO, unfinished, sizeof unfinished - 1)
                                            : ::write(STDERR_FILENO, complete, sizeof complete - 1);
  }
  struct sigaction defaults {};
  defaults.sa_handler = SIG_DFL;
  sigemptyset(&defaults.sa_mask);
  ::sigaction(signal_number, &defaults, nullptr);
  ::raise(signal_number);
}

// Installs the handler for `signal_number` unless the signal is ignored: a command started in
// the background with SIGINT ignored must stay immune to Ctrl-C.
void install_for(int signal_number) {
  struct sigaction old {};
  if (::sigaction(signal_number, nullptr, &old) != 0 || old.sa_handler == SIG_IGN) return;
  struct sigaction handler {};
  handler.sa_handler = remove_partials_and_reraise;
  sigemptyset(&handler.sa_mask);
  ::sigaction(signal_number, &handler, nullptr);
}

}  // namespace

void rename_into_place(const std::filesystem::path& partial, const std::filesystem::path& path, replace_mode mode) {
  std::error_code ec;
  struct stat target {};
  if (mode == replace_mode::unflushed && ::lstat(path.c_str(), &target) == 0 && S_ISREG(target.st_mode) &&
      ::renameat2(AT_FDCWD, partial.c_str(), AT_FDCWD, path.c_str(), RENAME_EXCHANGE) == 0) {
    // The old file is now under the partial name. Anything else there (the path became a
    // directory after the lstat) goes back where it was, and the new file is removed.
    if (::unlink(partial.c_str()) == 0) return;
    const std::string why = std::strerror(errno);
    if (::renameat2(AT_FDCWD, partial.c_str(), AT_FDCWD, path.c_str(), RENAME_EXCHANGE) == 0) {
      std::filesystem::remove(partial, ec);
      raise("cannot write '{}': it changed while being replaced: {}", path.string(), why);
    }
    raise("cannot write '{}': it changed while being replaced ({}); what was there is now '{}'", path.string(), why,
          partial.string());
  }
  std::filesystem::rename(partial, path, ec);
  if (!ec) return;
  const auto why = ec.message();
  std::filesystem::remove(partial, ec);
  raise("cannot write '{}': rename failed: {}", path.string(), why);
}

void install_partial_cleanup() {
  if (installed.exchange(true)) return;
  install_for(SIGINT);
  install_for(SIGTERM);
  install_for(SIGHUP);
  install_for(SIGPIPE);
}

partial_registration::partial_registration(const std::filesystem::path& path) {
  const auto& text = path.native();
  if (text.size() + 1 > max_path) return;
  for (int i = 0; i < max_slots; ++i) {
    auto& s = slots[static_cast<std::size_t>(i)];
    bool expected = false;
    if (!s.claimed.compare_exchange_strong(expected, true)) continue;
    s.generation.fetch_add(1);  // odd: being written
    std::memcpy(s.path.data(), text.c_str(), text.size() + 1);
    s.generation.fetch_add(1);  // even: stable
    s.live.store(true);
    slot_ = i;
    return;
  }
}

partial_registration::~partial_registration() {
  if (slot_ < 0) return;
  auto& s = slots[static_cast<std::size_t>(slot_)];
  s.live.store(false);
  s.claimed.store(false);
}

}  // namespace csipos
