// SPDX-License-Identifier: MIT
// One function per subcommand registers it with the CLI; each lives in its own file.
#pragma once

#include <CLI/CLI.hpp>

namespace csipos::app {

void add_simulate_command(CLI::App& app);
void add_sim_stats_command(CLI::App& app);
void add_inspect_command(CLI::App& app);
void add_features_command(CLI::App& app);
void add_train_command(CLI::App& app);
void add_predict_command(CLI::App& app);
void add_evaluate_command(CLI::App& app);
void add_fuse_command(CLI::App& app);
void add_experiment_command(CLI::App& app);
void add_import_command(CLI::App& app);
void add_match_command(CLI::App& app);

/// Threads to use when the user does not say: every core.
int default_thread_count();

}  // namespace csipos::app
