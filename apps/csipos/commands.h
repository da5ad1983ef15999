// SPDX-License-Identifier: MIT
// One function per subcommand registers it with the CLI; each lives in its own file. The
// commands that need a heavy library live in executables of their own (sibling_commands.h),
// which the csipos launcher runs for them, so every other command starts without loading those
// libraries (docs/architecture.md).
#pragma once

#include "sibling_commands.h"

#include <CLI/CLI.hpp>

namespace csipos::io {
struct prediction_file;
class dataset_reader;
struct dataset_header;
}  // namespace csipos::io
namespace csipos::features {
struct feature_config;
}  // namespace csipos::features
#include <fmt/format.h>

#include <array>
#include <stdexcept>
#include <string>
#include <string_view>

namespace csipos::app {

/// Registers sibling command `command` with its description from sibling_commands.h.
CLI::App* add_sibling_subcommand(CLI::App& app, std::string_view command);

// csipos-batch: the batch commands on datasets.
void add_simulate_command(CLI::App& app);
void add_sim_stats_command(CLI::App& app);
void add_inspect_command(CLI::App& app);
void add_features_command(CLI::App& app);
void add_evaluate_command(CLI::App& app);
void add_fuse_command(CLI::App& app);

// csipos-capture: the commands on real captures (libpcap).
void add_import_command(CLI::App& app);
void add_match_command(CLI::App& app);
void add_export_nexmon_command(CLI::App& app);

// The live system, Torch-free: the AP agent (csipos-agent: MQTT) and the central processor
// (csipos-live: MQTT, HTTP).
void add_agent_command(CLI::App& app);
void add_fusion_service_command(CLI::App& app);

// csipos-model: the commands that need LibTorch.
void add_train_command(CLI::App& app);
void add_predict_command(CLI::App& app);
void add_experiment_command(CLI::App& app);
void add_upgrade_model_command(CLI::App& app);

/// A command line that cannot work (a missing or contradictory option): run_cli reports it like
/// CLI11's own parse errors, with exit status 2.
struct usage_error : std::runtime_error {
  using std::runtime_error::runtime_error;
};
template <typename... Args>
[[noreturn]] void usage(fmt::format_string<Args...> format, Args&&... args) {
  throw usage_error(fmt::format(format, std::forward<Args>(args)...));
}

/// Threads to use when the user does not say: every core.
int default_thread_count();
/// A command's --threads: 0 (not given) is every core; otherwise it must be in [1, 4 x cores]
/// (usage error naming the flag).
int thread_count(int requested);

/// Checks the feature options against a dataset's OFDM grid before any work (the taps against
/// its tones, the first tap against W): the error names the flags and `file`, exit 1.
void check_features_fit(const features::feature_config& config, const io::dataset_header& header, const std::string& file);

/// The top-level application every csipos executable builds: name, description, --version, and one
/// subcommand required.
void set_up_app(CLI::App& app);

/// Parses and runs `app`: the only place that decides to exit. Library errors arrive as
/// exceptions and leave as one line on stderr and a status (1; 70 for an internal error).
int run_cli(CLI::App& app, int argc, char** argv);

}  // namespace csipos::app
