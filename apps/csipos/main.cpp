// SPDX-License-Identifier: MIT
// csipos: CSI-based indoor positioning with probability fusion. The front end: every command
// that needs no LibTorch runs here; train, predict and experiment run in csipos-model (beside
// this executable), started in place of this process, so `csipos --version`, `inspect`,
// `features` or `fuse` never pay LibTorch's loading (about a second on 2 cores).
#include "commands.h"

#include <fmt/format.h>

#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string_view>

namespace {

constexpr std::array<std::string_view, 4> model_commands{"train", "predict", "experiment", "agent"};

// The csipos-model executable next to this one: /proc/self/exe is the real file; without /proc,
// argv[0] when it names a path; else there is none to find (empty).
std::filesystem::path model_executable(const char* argv0) {
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) return self.parent_path() / "csipos-model";
  const std::filesystem::path given(argv0);
  if (given.has_parent_path()) return given.parent_path() / "csipos-model";
  return {};
}

// Replaces this process with csipos-model for a model command; returns only on failure.
int run_model_command(const std::string_view command, char** argv) {
  const auto path = model_executable(argv[0]);
  if (path.empty() || !std::filesystem::exists(path)) {
    fmt::print(stderr, "csipos {}: this build has no LibTorch ('{}' is missing): configure with -DCSIPOS_WITH_TORCH=ON\n",
               command, path.empty() ? std::string("csipos-model") : path.string());
    return 1;
  }
  ::execv(path.c_str(), argv);
  fmt::print(stderr, "csipos {}: cannot start '{}': {}\n", command, path.string(), std::strerror(errno));
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 1) {
    for (const auto c : model_commands) {
      if (c == argv[1]) return run_model_command(c, argv);
    }
  }
  CLI::App app;
  csipos::app::set_up_app(app);
  csipos::app::add_simulate_command(app);
  csipos::app::add_sim_stats_command(app);
  csipos::app::add_inspect_command(app);
  csipos::app::add_features_command(app);
  // Listed in --help here; run by csipos-model (above).
  app.add_subcommand("train", "train a positioning network on a dataset");
  app.add_subcommand("predict", "apply a trained model to a dataset");
  csipos::app::add_evaluate_command(app);
  csipos::app::add_fuse_command(app);
  app.add_subcommand("experiment", "train, fuse and evaluate the paper's methods; write a report");
  csipos::app::add_import_command(app);
  csipos::app::add_match_command(app);
  csipos::app::add_export_nexmon_command(app);
  app.add_subcommand("agent", "one AP, live: its Nexmon CSI frames into per-packet reports over MQTT");
  csipos::app::add_fusion_service_command(app);
  return csipos::app::run_cli(app, argc, argv);
}
