// SPDX-License-Identifier: MIT
// csipos-batch: the batch commands on datasets (simulate, sim-stats, inspect, features, evaluate,
// fuse), and `csipos --help`, which lists every command. The csipos launcher (launcher.cpp)
// starts this executable for them; the commands that need a heavy library run in executables of
// their own (sibling_commands.h).
#include "commands.h"

int main(int argc, char** argv) {
  CLI::App app;
  csipos::app::set_up_app(app);
  csipos::app::add_simulate_command(app);
  csipos::app::add_sim_stats_command(app);
  csipos::app::add_inspect_command(app);
  csipos::app::add_features_command(app);
  csipos::app::add_evaluate_command(app);
  csipos::app::add_fuse_command(app);
  // Listed in --help here; run by their own executables, which the launcher starts instead.
  for (const auto& c : csipos::app::sibling_commands) csipos::app::add_sibling_subcommand(app, c.command);
  return csipos::app::run_cli(app, argc, argv);
}
