// SPDX-License-Identifier: MIT
// csipos experiment (--scenario NAME | --config FILE | --train T.h5 --test S.h5) --out DIR
//                   [--suite NAME ...] [--train-rows N --test-rows N] [recipe options]
// Writes DIR/results.json, DIR/results.md, DIR/plots/*.png and DIR/config.json (the effective
// configuration); with a scenario, the simulated data goes to DIR/data/{train,test}.h5.
#include "commands.h"
#include "field_options.h"
#include "csipos/core/error.h"
#include "csipos/experiment/experiment.h"
#include "csipos/experiment/report.h"
#include "csipos/io/staged_directory.h"
#include "csipos/io/text_file.h"
#include "csipos/pipeline/campaign.h"
#include "progress_bar.h"
#include "scenario_options.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <fstream>
#include <optional>

namespace csipos::app {
namespace {

struct experiment_options {
  scenario_options scenario;
  std::string train, test, out;
  std::vector<std::string> suites;
  std::optional<std::size_t> train_rows, test_rows;
  std::uint64_t sim_seed = 1;
  int threads = 0;
  experiment::plot_options plots;
  /// The recipe, grid, features and sweep, declared by experiment_config's field list
  /// (experiment/experiment.h); the recipe's defaults are csipos train's (model/model.h).
  experiment::experiment_config config;
};

// DIR/config.json: the inputs, then every field of the effective configuration.
std::string config_json(const experiment_options& o, const experiment::experiment_config& c, const std::string& train,
                        const std::string& test) {
  nlohmann::ordered_json j;
  j["train"] = train;
  j["test"] = test;
  j["scenario"] = o.scenario.name.empty() ? o.scenario.config_path : o.scenario.name;
  j["sim_seed"] = o.sim_seed;
  json_field_writer writer(j);
  visit_fields(writer, c);
  return j.dump(2) + "\n";
}

// What DIR may hold when it is a report of a csipos from before the manifest
// (io/staged_directory.h), recognised by its results.json (the keys that csipos wrote, its data
// files named in it); nothing when DIR is anything else, so every file in it counts as foreign.
std::vector<std::string> earlier_report_files(const std::filesystem::path& dir) {
  std::error_code ec;
  if (std::filesystem::exists(dir / io::staged_directory::manifest_name, ec)) return {};
  std::ifstream in(dir / "results.json");
  if (!in) return {};
  const auto j = nlohmann::json::parse(in, nullptr, false);
  if (!j.is_object()) return {};
  for (const char* key : {"scenario", "n_train", "n_test", "grid", "methods", "suites", "train_file", "test_file", "elapsed_s"}) {
    if (!j.contains(key)) return {};
  }
  if (!j["methods"].is_array() || !j["train_file"].is_string() || !j["test_file"].is_string()) return {};
  std::vector<std::string> files = {"config.json", "results.json", "results.md", "plots/", "plots/data/", "plots/*.png",
                                    "plots/plots.gp", "plots/gnuplot.log", "plots/data/*.dat"};
  for (const char* key : {"train_file", "test_file"}) {  // the data it simulated, only as results.json names it
    const std::filesystem::path named = j[key].get<std::string>();
    if (named.parent_path().filename() == "data" &&
        std::filesystem::equivalent(named.parent_path().parent_path(), dir, ec)) {
      files.push_back("data/");
      files.push_back("data/" + named.filename().string());
    }
  }
  return files;
}

void run_experiment_command(const experiment_options& o) {
  const bool from_files = !o.train.empty() || !o.test.empty();
  const bool from_scenario = !o.scenario.name.empty() || !o.scenario.config_path.empty();
  if (from_files == from_scenario) usage("give either --scenario/--config or --train and --test");
  if (from_files && (o.train.empty() || o.test.empty())) usage("--train and --test go together");
  experiment::experiment_config c = o.config;
  // Unknown suite names fail before anything is simulated or trained.
  experiment::set_suites(c, o.suites.empty() ? std::vector<std::string>{"paper"} : o.suites);
  // The report is built beside DIR and swapped in whole (io/staged_directory.h): an
  // interrupted or failed run leaves DIR as the last complete run left it.
  std::vector<std::filesystem::path> inputs;
  if (from_files) inputs = {o.train, o.test};
  if (!o.scenario.config_path.empty()) inputs.emplace_back(o.scenario.config_path);
  if (!c.base.grid.file.empty()) inputs.emplace_back(c.base.grid.file);
  io::staged_directory out(o.out, "experiment", inputs, earlier_report_files(o.out));
  const auto& dir = out.staging();
  const int threads = thread_count(o.threads);
  std::string train_path = o.train, test_path = o.test;
  if (from_scenario) {
    const auto s = o.scenario.load();
    // Test rows dealt out of the survey walk are neighbours of training rows: the calibration
    // rows are dealt out alike (docs/fusion.md, "Calibrated covariances"), unless asked otherwise.
    if (s.test_trajectory.kind == sim::trajectory_kind::holdout &&
        c.base.training.calibration_stretches == nn::training_config{}.calibration_stretches) {
      c.base.training.calibration_stretches = 0;
      fmt::print(stderr, "the test rows are dealt out of the survey walk: the calibration rows are too (--calibration-stretches 0)\n");
    }
    pipeline::campaign_request request;
    request.scenario = s;
    request.seed = o.sim_seed;
    request.num_train = o.train_rows.value_or(static_cast<std::size_t>(s.default_num_train));
    request.num_test = o.test_rows.value_or(static_cast<std::size_t>(s.default_num_test));
    request.out_dir = dir / "data";
    request.num_threads = threads;
    request.created_by = "csipos 0.1.0 experiment";
    fmt::print(stderr, "simulating '{}': {} train + {} test rows\n", s.name, request.num_train, request.num_test);
    progress_bar bar("simulate", "rows");
    request.progress = [&](std::size_t done, std::size_t total) { bar.update(done, total); };
    const auto summary = pipeline::simulate_campaign(request);
    bar.finish();
    train_path = summary.train_path.string();
    test_path = summary.test_path.string();
  }
  const io::dataset_reader train(train_path), test(test_path);
  if (o.suites.empty() && from_files) {
    c.suites = experiment::suites_for(train.header());
    c.skip_unsupported = false;
  }
  c.base.training.threads = threads;
  c.threads = threads;
  try {
    c.base.grid.counts = pipeline::counts_per_axis(c.base.grid, train.header().num_dims);
  } catch (const error& e) {
    usage("--grid: {}", e.what());
  }
  experiment::validate(c);
  check_features_fit(c.base.input.features, train.header(), train_path);
  // Where the data will be once the report is in place.
  const std::string train_shown =
      from_scenario ? out.final_path("data/train.h5").string() : std::filesystem::absolute(train_path).lexically_normal().string();
  const std::string test_shown =
      from_scenario ? out.final_path("data/test.h5").string() : std::filesystem::absolute(test_path).lexically_normal().string();
  io::write_text_file(dir / "config.json", config_json(o, c, train_shown, test_shown));
  std::vector<std::string> suite_names;
  for (const auto s : c.suites) suite_names.push_back(experiment::to_string(s));
  fmt::print(stderr, "experiment on '{}' ({} train, {} test rows): suites {}{}; {} epochs per network, {} threads\n",
             train.header().scenario, train.num_samples(), test.num_samples(), fmt::join(suite_names, ", "),
             c.skip_unsupported ? " (those the data supports)" : "", c.base.training.epochs, threads);
  const auto start = std::chrono::steady_clock::now();
  auto report = [&] {
    try {
      return experiment::run_experiment(train, test, c, [&](const std::string& line) {
        const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        fmt::print(stderr, "[{:6.1f} s] {}\n", t, line);
      });
    } catch (const error& e) {  // a library message names fields; the user typed flags
      raise("{}", with_flags(with_flags(e.what(), c.base.training, "training_config"), c.base.input.features, "feature_config"));
    }
  }();
  report.train_file = train_shown;
  report.test_file = test_shown;
  // The numbers first: a plot that fails costs its figures, never the run.
  io::write_text_file(dir / "results.json", experiment::results_json(report));
  std::string why_not;
  std::vector<std::string> plots;
  try {
    plots = experiment::write_plots(report, dir, why_not, o.plots);
  } catch (const std::exception& e) {  // csipos::error, or the file system's own
    why_not = fmt::format("{}; the tables are complete, the plots are not", e.what());
  }
  if (!why_not.empty()) fmt::print(stderr, "note: {}\n", why_not);
  io::write_text_file(dir / "results.md", experiment::results_markdown(report, plots));
  out.commit();
  fmt::print("{} methods in {:.0f} s; report: {}, {}, {} plots in {}\n", report.methods.size(), report.elapsed_s,
             out.final_path("results.md").string(), out.final_path("results.json").string(), plots.size(),
             out.final_path("plots").string());
}

}  // namespace

void add_experiment_command(CLI::App& app) {
  auto o = std::make_shared<experiment_options>();
  auto* cmd = add_sibling_subcommand(app, "experiment");
  o->scenario.add_to(*cmd);
  cmd->add_option("--train", o->train, "training dataset (instead of a scenario)");
  cmd->add_option("--test", o->test, "test dataset (instead of a scenario)");
  cmd->add_option("--out", o->out, "report directory (created if missing)")->required();
  cmd->add_option("--suite", o->suites,
                  "multi-antenna, multi-point, multi-point-multi-antenna, compare, grid-sweep or paper (repeatable; "
                  "default: paper for a scenario, what the data supports for files)");
  cmd->add_option("--train-rows", o->train_rows, "simulated training rows (default: the scenario's)")->check(at_least(1));
  cmd->add_option("--test-rows", o->test_rows, "simulated test rows (default: the scenario's)")->check(at_least(1));
  cmd->add_option("--sim-seed", o->sim_seed, "simulation seed")->capture_default_str();
  // The shared recipe, grid, targets, feature options and sweep from experiment_config's field
  // list: the same options as `csipos train`, less those each method sets itself.
  cli_field_binder fields(*cmd, {"type", "per_tx", "output"});
  experiment::visit_fields(fields, o->config);
  alternatives(*cmd, "--grid", "--grid-file");
  refinements_of(*cmd, "--augment", {"--augment-gain-db", "--augment-snr-db", "--augment-delay"});
  cmd->add_option("--threads", o->threads, "threads (default: all cores)");
  cmd->add_flag("--cdf-log", o->plots.cdf_log_x, "error CDFs on a log axis (default: linear, up to 1.15 x the largest p95)");
  cmd->callback([o, cmd] {
    // What only a simulated campaign uses is refused with files, not ignored (and recorded).
    if (!o->train.empty() || !o->test.empty()) {
      for (const char* flag : {"--bandwidth-mhz", "--format", "--train-rows", "--test-rows", "--sim-seed"}) {
        if (cmd->count(flag) > 0) usage("{} shapes the simulated campaign of --scenario; with --train and --test it would do nothing", flag);
      }
    }
    run_experiment_command(*o);
  });
}

}  // namespace csipos::app
