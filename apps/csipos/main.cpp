// SPDX-License-Identifier: MIT
// csipos: CSI-based indoor positioning with probability fusion. The front end: the batch commands
// on datasets run here. The commands that need a heavy library run in an executable of their own
// beside this one, started in place of this process, so `csipos --version`, `inspect`,
// `features` or `fuse` never load them (docs/architecture.md):
//   csipos-model    train, predict, experiment, upgrade-model   LibTorch (about a second on 2 cores)
//   csipos-capture  import, match, export-nexmon                libpcap and its 9 libraries
//   csipos-agent    agent                                       libmosquitto (no LibTorch, no HTTP)
//   csipos-live     fusion-service                              libmosquitto, cpp-httplib, OpenSSL
#include "commands.h"

#include <fmt/format.h>

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string_view>

namespace {

// The executable `name` next to this one: /proc/self/exe is the real file; without /proc,
// argv[0] when it names a path; else there is none to find (empty).
std::filesystem::path sibling_executable(const char* argv0, std::string_view name) {
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) return self.parent_path() / name;
  const std::filesystem::path given(argv0);
  if (given.has_parent_path()) return given.parent_path() / name;
  return {};
}

// Replaces this process with the command's executable; returns only on failure.
int run_sibling_command(const csipos::app::sibling_command& c, char** argv) {
  const auto path = sibling_executable(argv[0], c.executable);
  if (path.empty() || !std::filesystem::exists(path)) {
    const std::string shown = path.empty() ? std::string(c.executable) : path.string();
    if (c.executable == "csipos-model") {
      fmt::print(stderr, "csipos {}: this build has no LibTorch ('{}' is missing): configure with -DCSIPOS_WITH_TORCH=ON\n",
                 c.command, shown);
    } else {
      fmt::print(stderr, "csipos {}: '{}' is missing: it is built beside csipos (cmake --build)\n", c.command, shown);
    }
    return 1;
  }
  ::execv(path.c_str(), argv);
  fmt::print(stderr, "csipos {}: cannot start '{}': {}\n", c.command, path.string(), std::strerror(errno));
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 1) {
    for (const auto& c : csipos::app::sibling_commands) {
      if (c.command == argv[1]) return run_sibling_command(c, argv);
    }
  }
  CLI::App app;
  csipos::app::set_up_app(app);
  csipos::app::add_simulate_command(app);
  csipos::app::add_sim_stats_command(app);
  csipos::app::add_inspect_command(app);
  csipos::app::add_features_command(app);
  csipos::app::add_evaluate_command(app);
  csipos::app::add_fuse_command(app);
  // Listed in --help here; run by their own executables (above).
  for (const auto& c : csipos::app::sibling_commands) csipos::app::add_sibling_subcommand(app, c.command);
  return csipos::app::run_cli(app, argc, argv);
}
