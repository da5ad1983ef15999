// SPDX-License-Identifier: MIT
// csipos simulate --scenario NAME --out DIR [--train N] [--test N] [--seed S] [--config FILE]
#include "commands.h"
#include "field_options.h"
#include "csipos/core/error.h"
#include "csipos/pipeline/campaign.h"
#include "progress_bar.h"
#include "scenario_options.h"

#include <fmt/format.h>

#include <limits>
#include <optional>

namespace csipos::app {
namespace {

struct simulate_options {
  scenario_options scenario;
  std::string out_dir;
  std::optional<std::size_t> num_train, num_test;
  std::uint64_t seed = 1;
  int threads = 0;
  bool dump_config = false;
};

void run_simulate(const simulate_options& o) {
  const auto s = o.scenario.load();
  if (o.dump_config) {
    fmt::print("{}", sim::to_json(s));
    return;
  }
  if (o.out_dir.empty()) usage("--out DIR is required");
  pipeline::campaign_request request;
  request.scenario = s;
  request.seed = o.seed;
  request.num_train = o.num_train.value_or(static_cast<std::size_t>(s.default_num_train));
  request.num_test = o.num_test.value_or(static_cast<std::size_t>(s.default_num_test));
  request.out_dir = o.out_dir;
  request.num_threads = thread_count(o.threads);
  request.created_by = "csipos 0.1.0 simulate";
  fmt::print(stderr, "simulating '{}' ({} AP{}, {}x{} antennas, {} {:.0f} MHz, W = {}): {} train + {} test rows, seed {}, {} threads\n",
             s.name, s.aps.size(), s.aps.size() == 1 ? "" : "s", s.aps[0].num_rx, s.ue.num_tx,
             s.format == sim::ofdm_format::he ? "HE" : "VHT", s.bandwidth_hz / 1e6, sim::numerology_of(s).num_subcarriers, request.num_train, request.num_test, request.seed,
             request.num_threads);
  progress_bar bar("simulate", "rows");
  request.progress = [&](std::size_t done, std::size_t total) { bar.update(done, total); };
  const auto summary = pipeline::simulate_campaign(request);
  bar.finish();
  const double rows = static_cast<double>(summary.num_train + summary.num_test);
  fmt::print("wrote {} ({} rows) and {} ({} rows) in {:.1f} s ({:.0f} rows/s)\n",
             summary.train_path.string(), summary.num_train, summary.test_path.string(),
             summary.num_test, summary.elapsed_s, rows / summary.elapsed_s);
}

}  // namespace

void add_simulate_command(CLI::App& app) {
  auto options = std::make_shared<simulate_options>();
  auto* cmd = app.add_subcommand(
      "simulate", "simulate a measurement campaign into DIR/train.h5 and DIR/test.h5");
  options->scenario.add_to(*cmd);
  cmd->add_option("--out", options->out_dir, "output directory (created if missing)");
  cmd->add_option("--train", options->num_train, "training rows (default: the scenario's)")
      ->check(at_least(1));
  cmd->add_option("--test", options->num_test, "test rows (default: the scenario's)")
      ->check(at_least(1));
  cmd->add_option("--seed", options->seed, "random seed (paths, people, impairments, noise)");
  cmd->add_option("--threads", options->threads, "worker threads (default: all cores)");
  cmd->add_flag("--dump-config", options->dump_config,
                "print the scenario as JSON (a template for --config) and exit");
  cmd->callback([options] { run_simulate(*options); });
}

}  // namespace csipos::app
