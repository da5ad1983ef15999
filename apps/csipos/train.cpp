// SPDX-License-Identifier: MIT
// csipos train --train train.h5 --out model.ckpt [--ap B|all] [--tx M|all]
//   [--features autocorr|autocorr-freq|beamspace] [--output probmap|coords] [--grid 22 | --grid-file F]
#include "commands.h"
#include "csipos/io/output_path.h"
#include "field_options.h"
#include "csipos/core/error.h"
#include "csipos/model/checkpoint.h"
#include "csipos/model/model.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace csipos::app {
namespace {

struct train_options {
  std::string train, out;
  bool quiet = false;
  int threads = 0;
  /// Every model option, declared by model_spec's field list (model/model.h).
  model::model_spec spec;
};

// Where the held-back rows came from, from the card's ranges: "dataset rows 14400 to 15999",
// or "the last 80 rows of each of 20 stretches of the file (dataset rows 720 to 15999)".
std::string held_rows_text(const std::vector<std::int64_t>& ranges, std::size_t num_rows) {
  if (ranges.empty()) return "no rows";
  const auto last = ranges.back() == std::numeric_limits<std::int64_t>::max() ? std::string("its end")
                                                                                : std::to_string(ranges.back() - 1);
  if (ranges.size() == 2) return fmt::format("dataset rows {} to {}", ranges.front(), last);
  const std::size_t stretches = ranges.size() / 2;
  if (stretches == num_rows) {
    return fmt::format("one row in every ~{} of the file (dataset rows {} to {})",
                       (ranges.back() - ranges.front() + static_cast<std::int64_t>(num_rows) / 2) / static_cast<std::int64_t>(num_rows),
                       ranges.front(), last);
  }
  return fmt::format("the last ~{} rows of each of {} stretches of the file (dataset rows {} to {})",
                     (num_rows + stretches / 2) / stretches, stretches, ranges.front(), last);
}

void run_train(train_options o) {
  auto& spec = o.spec;
  spec.training.threads = thread_count(o.threads);
  // Refused before a single epoch: an output that cannot be written, or the training set itself.
  const std::filesystem::path inputs[] = {o.train};
  io::check_output_path(o.out, inputs, io::output_kind::model);
  if (!spec.grid.file.empty()) {
    const std::filesystem::path grid_input[] = {spec.grid.file};
    io::check_output_path(o.out, grid_input, io::output_kind::model);
  }
  const io::dataset_reader reader(o.train);
  try {
    spec.grid.counts = pipeline::counts_per_axis(spec.grid, reader.header().num_dims);
  } catch (const error& e) {
    usage("--grid: {}", e.what());
  }

  check_features_fit(spec.input.features, reader.header(), o.train);
  const auto receivers = pipeline::named_selection(spec.input, reader.header(), o.train);
  fmt::print(stderr, "training {} model on '{}' ({} rows): {}, features {} ({}), {} threads\n",
             nn::to_string(spec.network.output), o.train, reader.num_samples(),
             receivers.receiver() ? label(*receivers.receiver()) : fmt::format("every AP stacked, TX {}", tx_name(receivers.tx)), features::to_string(spec.input.features.type),
             features::to_string(spec.input.features.delay), spec.training.threads);
  const int epochs = spec.training.epochs;
  auto progress = [&](const nn::epoch_report& e) {
    if (o.quiet) return;
    const std::string validation =
        std::isnan(e.validation_mean_m) ? std::string("no validation rows") : fmt::format("validation mean {:6.2f} cm", 100 * e.validation_mean_m);
    fmt::print(stderr, "epoch {:3}/{}  loss {:.5f}  {}  lr {:.2e}  {:.0f} samples/s\n", e.epoch, epochs, e.train_loss,
               validation, e.learning_rate, e.samples_per_s);
  };
  const auto m = [&] {
    try {
      return model::train_model(reader, spec, progress);
    } catch (const error& e) {
      raise("{}", with_flags(e.what(), spec.training, "training_config"));
    }
  }();
  model::save_model(m, o.out);
  const std::string kept = m.report.num_validation == 0
                               ? fmt::format("no validation rows, the last epoch ({}) kept", m.report.best_epoch)
                               : fmt::format("best epoch {} with validation mean error {:.2f} cm", m.report.best_epoch,
                                             100 * m.report.best_validation_mean_m);
  const std::string grid = m.grid.points.empty() ? std::string() : fmt::format(", a map of {} grid points", m.grid.size());
  fmt::print("trained {} parameters{} on {} rows ({} for validation) in {:.1f} s, {} products; {}; saved '{}'\n",
             m.model.num_parameters(), grid, m.report.num_train, m.report.num_validation, m.report.elapsed_s,
             nn::to_string(m.report.precision), kept, o.out);
  if (m.calibration.fitted()) {
    const auto& c = m.calibration;
    const auto pct = [](const std::vector<double>& v) { return fmt::format("{:.1f} / {:.1f} / {:.1f} %", 100 * v[0], 100 * v[1], 100 * v[2]); };
    fmt::print("calibration: {} held-back rows ({}); the maps' 50 / 90 / 95 % ellipses held {}; covariance x {:.3g} "
               "(its ellipses {}); calibrated ellipses x {:.3g} / {:.3g} / {:.3g} of the map's: {}\n",
               c.num_rows, held_rows_text(m.calibration_rows, c.num_rows), pct(c.raw_covered), c.variance_scale, pct(c.gaussian_covered), c.level_scales[0],
               c.level_scales[1], c.level_scales[2], pct(c.calibrated_covered));
  } else if (!m.calibration_rows.empty()) {
    fmt::print("calibration: none could be fitted on the {} held-back rows ({}; a level's quantile of their distances is zero: "
               "truths exactly on their estimates); the maps state their own covariance\n",
               m.held_back.num_rows, held_rows_text(m.calibration_rows, m.held_back.num_rows));
  } else if (m.spec.network.output == nn::output_kind::probmap && spec.training.calibration_fraction > 0) {
    fmt::print("calibration: none; {} x {} rows is fewer than {} held-back rows, so every row trained and the maps state their "
               "own covariance\n",
               spec.training.calibration_fraction, m.report.num_train + m.report.num_validation, eval::min_calibration_rows);
  }
  if (m.target_counts.projected + m.target_counts.rejected > 0) {
    fmt::print("targets: {} inside the grid's hull, {} projected onto it, {} rejected (--outside {})\n",
               m.target_counts.inside, m.target_counts.projected, m.target_counts.rejected,
               grid::to_string(spec.targets.outside));
  }
}

}  // namespace

void add_train_command(CLI::App& app) {
  auto o = std::make_shared<train_options>();
  auto* cmd = add_sibling_subcommand(app, "train");
  cmd->add_option("--train", o->train, "training dataset")->required();
  cmd->add_option("--out", o->out, "checkpoint to write")->required();
  cmd->add_option("--threads", o->threads, "threads (default: all cores)");
  // Every model option from model_spec's field list (model/model.h): the receivers, features,
  // network, recipe, grid, targets and augmentation - the same ones `csipos experiment` has.
  cli_field_binder fields(*cmd);
  model::visit_fields(fields, o->spec);
  alternatives(*cmd, "--grid", "--grid-file");
  refinements_of(*cmd, "--augment", {"--augment-gain-db", "--augment-snr-db", "--augment-delay"});
  cmd->add_flag("--quiet", o->quiet, "no per-epoch lines");
  cmd->callback([o] { run_train(*o); });
}

}  // namespace csipos::app
