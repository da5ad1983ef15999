// SPDX-License-Identifier: MIT
// csipos sim-stats [--scenario NAME | --config FILE | --all]: the sanity table of
// docs/simulator.md, measured on the clean simulated channel.
#include "commands.h"
#include "csipos/sim/channel_stats.h"
#include "scenario_options.h"

#include <fmt/format.h>

namespace csipos::app {
namespace {

struct sim_stats_options {
  scenario_options scenario;
  bool all = false;
  std::size_t positions = 300;
  std::uint64_t seed = 1;
};

void run_sim_stats(const sim_stats_options& o) {
  std::vector<sim::scenario> scenarios;
  if (o.all) {
    for (const auto& name : sim::preset_names()) scenarios.push_back(sim::preset(name));
  } else {
    scenarios.push_back(o.scenario.load());
  }
  fmt::print("| scenario | AP | RMS delay spread [ns] | max excess delay [ns] | K-factor [dB] | "
             "path gain [dB] | power beyond CP | corr 1 cm | corr 5 cm | corr 30 cm |\n");
  fmt::print("|---|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& s : scenarios) {
    for (std::size_t b = 0; b < s.aps.size(); ++b) {
      const auto st = sim::measure_channel_stats(s, b, o.positions, o.seed);
      fmt::print("| {} | {} | {:.1f} | {:.1f} | {:.1f} | {:.1f} to {:.1f} | {:.1e} | {:.3f} | {:.3f} | {:.3f} |\n",
                 s.name, s.aps[b].name, st.rms_delay_spread_s * 1e9, st.max_excess_delay_s * 1e9,
                 st.k_factor_db, st.path_gain_min_db, st.path_gain_max_db, st.power_beyond_cp,
                 st.correlation_1cm, st.correlation_5cm, st.correlation_30cm);
    }
  }
  fmt::print("\nmedians over {} random positions per AP (path gain: min to max), seed {}\n",
             o.positions, o.seed);
}

}  // namespace

void add_sim_stats_command(CLI::App& app) {
  auto options = std::make_shared<sim_stats_options>();
  auto* cmd = app.add_subcommand("sim-stats", "measure the simulated channel's statistics");
  options->scenario.add_to(*cmd);
  cmd->add_flag("--all", options->all, "every built-in preset");
  cmd->add_option("--positions", options->positions, "random positions per AP")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", options->seed, "random seed");
  cmd->callback([options] { run_sim_stats(*options); });
}

}  // namespace csipos::app
