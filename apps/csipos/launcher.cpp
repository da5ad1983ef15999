// SPDX-License-Identifier: MIT
// csipos: CSI-based indoor positioning with probability fusion. The launcher every command goes
// through: it starts the executable that runs the command in its own place (execv), with the
// same arguments, so each process maps only the libraries its command uses (docs/architecture.md):
//   csipos-batch    simulate, sim-stats, inspect, features, evaluate, fuse, --help, --version
//   csipos-model    train, predict, experiment, upgrade-model   LibTorch (about a second on 2 cores)
//   csipos-capture  import, match, export-nexmon                libpcap (opened on the first read)
//   csipos-agent    agent                                       libmosquitto; no LibTorch or HTTP
//   csipos-live     fusion-service                              libmosquitto, cpp-httplib, OpenSSL
// It links libc alone (no libstdc++, fmt or CLI11: constant data and C calls only), so the hop
// costs about what starting /bin/true does, instead of a dozen libraries' page faults before
// the real start.
#include "sibling_commands.h"

#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstring>

namespace {

using csipos::app::batch_executable;
using csipos::app::sibling_commands;

// The directory of this executable: /proc/self/exe is the real file; without /proc, argv[0]
// when it names a path. Empty when there is none to find.
void own_directory(const char* argv0, char (&dir)[PATH_MAX]) {
  dir[0] = '\0';
  const ssize_t n = ::readlink("/proc/self/exe", dir, sizeof dir - 1);
  if (n > 0 && static_cast<std::size_t>(n) < sizeof dir - 1) {  // a full buffer may be a cut path
    dir[n] = '\0';
  } else if (std::strchr(argv0, '/') != nullptr && std::strlen(argv0) < sizeof dir) {
    std::strcpy(dir, argv0);
  } else {
    return;
  }
  char* slash = std::strrchr(dir, '/');
  if (slash != nullptr) slash[1] = '\0';
}

}  // namespace

int main(int argc, char** argv) {
  std::string_view executable = batch_executable, command;
  if (argc > 1) {
    for (const auto& c : sibling_commands) {
      if (c.command == argv[1]) executable = c.executable, command = c.command;
    }
  }
  char path[PATH_MAX];
  own_directory(argv[0], path);
  const std::size_t dir_length = std::strlen(path);
  if (dir_length == 0 || dir_length + executable.size() >= sizeof path) {
    std::fprintf(stderr, "csipos: cannot find the directory of this executable to start '%.*s'\n",
                 static_cast<int>(executable.size()), executable.data());
    return 1;
  }
  std::memcpy(path + dir_length, executable.data(), executable.size());
  path[dir_length + executable.size()] = '\0';
  ::execv(path, argv);
  const int why = errno;
  const char* name = command.empty() ? "csipos" : argv[1];
  if (why == ENOENT && executable == "csipos-model") {
    std::fprintf(stderr, "csipos %s: this build has no LibTorch ('%s' is missing): configure with -DCSIPOS_WITH_TORCH=ON\n", name, path);
  } else if (why == ENOENT) {
    std::fprintf(stderr, "csipos %s: '%s' is missing: it is built beside csipos (cmake --build)\n", name, path);
  } else {
    std::fprintf(stderr, "csipos %s: cannot start '%s': %s\n", name, path, std::strerror(why));
  }
  return 1;
}
