// SPDX-License-Identifier: MIT
// csipos sim-stats [--scenario NAME | --config FILE | --all]: the sanity table of
// docs/simulator.md, measured on the clean simulated channel.
#include "commands.h"
#include "field_options.h"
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
  fmt::print("| scenario | AP | RMS delay spread [ns] | K-factor [dB] | AP azimuth spread [deg] | "
             "max excess delay [ns] | path gain [dB] | power beyond CP | corr 1 cm | corr 5 cm | "
             "corr 30 cm |\n");
  fmt::print("|---|---|---|---|---|---|---|---|---|---|---|\n");
  // Log-normal statistics as "median (sigma of log10)", K as "median (sigma dB)".
  auto lognormal = [](double median, double lg_sigma) { return fmt::format("{:.1f} ({:.2f})", median, lg_sigma); };
  for (const auto& s : scenarios) {
    for (std::size_t b = 0; b < s.aps.size(); ++b) {
      const auto st = sim::measure_channel_stats(s, b, o.positions, o.seed);
      fmt::print("| {} | {} | {} | {:.1f} ({:.1f}) | {} | {:.1f} | {:.1f} to {:.1f} | {:.1e} | {:.3f} | {:.3f} | {:.3f} |\n",
                 s.name, s.aps[b].name, lognormal(st.rms_delay_spread_s * 1e9, st.lg_delay_spread_sigma),
                 st.k_factor_db, st.k_factor_sigma_db,
                 lognormal(st.ap_azimuth_spread_deg, st.lg_ap_azimuth_spread_sigma),
                 st.max_excess_delay_s * 1e9, st.path_gain_min_db, st.path_gain_max_db,
                 st.power_beyond_cp, st.correlation_1cm, st.correlation_5cm, st.correlation_30cm);
    }
    const auto band = sim::published_band_of(s);
    fmt::print("| *{}* | {} | {} | {} | {} | | | | | | |\n", s.name, band.source,
               lognormal(band.delay_spread_s * 1e9, band.lg_delay_spread_sigma),
               band.has_k_factor ? fmt::format("{:.1f} ({:.1f})", band.k_factor_db, band.k_factor_sigma_db) : "-",
               lognormal(band.ap_azimuth_spread_deg, band.lg_ap_azimuth_spread_sigma));
  }
  fmt::print("\nmedians over {} random positions per AP (in brackets: the standard deviation of log10, "
             "or of dB for K; path gain: min to max), seed {}; italic rows: the published band\n",
             o.positions, o.seed);
}

}  // namespace

void add_sim_stats_command(CLI::App& app) {
  auto options = std::make_shared<sim_stats_options>();
  auto* cmd = app.add_subcommand("sim-stats", "measure the simulated channel's statistics");
  options->scenario.add_to(*cmd);
  cmd->add_flag("--all", options->all, "every built-in preset");
  cmd->add_option("--positions", options->positions, "random positions per AP")
      ->check(at_least(1));
  cmd->add_option("--seed", options->seed, "random seed");
  cmd->callback([options] { run_sim_stats(*options); });
}

}  // namespace csipos::app
