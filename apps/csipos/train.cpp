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
#include <optional>

namespace csipos::app {
namespace {

struct train_options {
  std::string train, out, ap = "0", tx = "all", features = "autocorr-freq", delay = "ls", output = "probmap";
  std::string grid_file, outside = "project";
  std::vector<int> grid{22};
  std::vector<int> hidden;
  double margin_m = 0.0, epsilon_m = 0.0;
  bool compact = true, quiet = false;
  int taps = 0, first_tap = 0, threads = 0;
  nn::training_config training;
  pipeline::augmentation_config augmentation;
};

// An index, or 'all' (empty).
std::optional<int> parse_index(const std::string& text, const char* option) {
  if (text == "all") return std::nullopt;
  try {
    std::size_t used = 0;
    const int v = std::stoi(text, &used);
    if (used == text.size() && v >= 0) return v;
  } catch (const std::exception&) {
  }
  usage("{} {}: must be a non-negative index or 'all'", option, text);
}

void run_train(train_options o) {
  model::model_spec spec;
  spec.input.features.type = features::feature_type_from_string(o.features);
  spec.input.features.delay = features::delay_method_from_string(o.delay);
  spec.input.features.num_taps = o.taps;
  spec.input.features.first_tap = o.first_tap;
  spec.input.features.compact = o.compact;
  spec.input.ap = parse_index(o.ap, "--ap");
  spec.input.tx = parse_index(o.tx, "--tx");
  spec.network.output = nn::output_kind_from_string(o.output);
  if (!o.hidden.empty()) spec.network.hidden = o.hidden;
  spec.training = o.training;
  spec.training.threads = thread_count(o.threads);
  spec.augmentation = o.augmentation;
  spec.grid.file = o.grid_file;
  spec.grid.margin_m = o.margin_m;
  spec.targets.epsilon_m = o.epsilon_m;
  spec.targets.outside = grid::outside_policy_from_string(o.outside);
  // Refused before a single epoch: an output that cannot be written, or the training set itself.
  const std::filesystem::path inputs[] = {o.train};
  io::check_output_path(o.out, inputs);
  if (!o.grid_file.empty()) {
    const std::filesystem::path grid_input[] = {o.grid_file};
    io::check_output_path(o.out, grid_input);
  }
  const io::dataset_reader reader(o.train);
  spec.grid.counts.assign(static_cast<std::size_t>(reader.header().num_dims), o.grid[0]);
  if (o.grid.size() == spec.grid.counts.size()) spec.grid.counts = o.grid;
  else if (o.grid.size() != 1) usage("--grid takes one count (square grid) or one per axis");

  fmt::print(stderr, "training {} model on '{}' ({} rows): AP {}, TX {}, features {} ({}), {} threads\n",
             o.output, o.train, reader.num_samples(), o.ap, o.tx, o.features, o.delay, spec.training.threads);
  const int epochs = spec.training.epochs;
  auto progress = [&](const nn::epoch_report& e) {
    if (o.quiet) return;
    const std::string validation =
        std::isnan(e.validation_mean_m) ? std::string("no validation rows") : fmt::format("validation mean {:6.2f} cm", 100 * e.validation_mean_m);
    fmt::print(stderr, "epoch {:3}/{}  loss {:.5f}  {}  lr {:.2e}  {:.0f} samples/s\n", e.epoch, epochs, e.train_loss,
               validation, e.learning_rate, e.samples_per_s);
  };
  const auto m = model::train_model(reader, spec, progress);
  model::save_model(m, o.out);
  const std::string kept = m.report.num_validation == 0
                               ? fmt::format("no validation rows, the last epoch ({}) kept", m.report.best_epoch)
                               : fmt::format("best epoch {} with validation mean error {:.2f} cm", m.report.best_epoch,
                                             100 * m.report.best_validation_mean_m);
  fmt::print("trained {} parameters on {} rows ({} for validation) in {:.1f} s; {}; saved '{}'\n",
             m.model.num_parameters(), m.report.num_train, m.report.num_validation, m.report.elapsed_s, kept, o.out);
  if (m.target_counts.projected + m.target_counts.rejected > 0) {
    fmt::print("targets: {} inside the grid's hull, {} projected onto it, {} rejected (--outside {})\n",
               m.target_counts.inside, m.target_counts.projected, m.target_counts.rejected, o.outside);
  }
}

}  // namespace

void add_train_command(CLI::App& app) {
  auto o = std::make_shared<train_options>();
  auto* cmd = app.add_subcommand("train", "train a positioning network on a dataset");
  cmd->add_option("--train", o->train, "training dataset")->required();
  cmd->add_option("--out", o->out, "checkpoint to write")->required();
  cmd->add_option("--ap", o->ap, "AP index, or 'all' for stacked features of every AP")->capture_default_str();
  cmd->add_option("--tx", o->tx, "TX antenna index (its own feature vector), or 'all'")->capture_default_str();
  cmd->add_option("--features", o->features, "autocorr (paper), autocorr-freq (offset-invariant) or beamspace")
      ->capture_default_str();
  cmd->add_option("--delay", o->delay, "delay transform: ls or ifft")->capture_default_str();
  cmd->add_option("--taps", o->taps, "delay taps C (default: the dataset's CP length)");
  cmd->add_option("--first-tap", o->first_tap, "first delay tap");
  cmd->add_flag("--compact,!--full-features", o->compact,
                "non-redundant half of the autocorrelation (default; an isometry of the full one) or the full one");
  cmd->add_option("--output", o->output, "probmap (probability map) or coords (coordinates)")->capture_default_str();
  cmd->add_option("--grid", o->grid, "regular grid points per axis (one value: square)")->capture_default_str();
  cmd->add_option("--grid-file", o->grid_file, "irregular grid points (CSV x,y[,z] or HDF5 /grid_points)");
  cmd->add_option("--grid-margin", o->margin_m, "grow the training positions' box by this [m]");
  cmd->add_option("--epsilon", o->epsilon_m, "target tolerance |G p - x| <= eps [m]")->capture_default_str();
  cmd->add_option("--outside", o->outside, "positions outside the grid's hull: project or reject")
      ->capture_default_str();
  cmd->add_option("--hidden", o->hidden, "five hidden widths (default 1024 512 512 256 256)")->expected(5);
  cmd->add_option("--threads", o->threads, "threads (default: all cores)");
  // The recipe and the augmentation: their field lists declare the options (nn/model.h,
  // pipeline/augmentation.h), the same ones `csipos experiment` has.
  cli_field_binder fields(*cmd);
  nn::visit_fields(fields, o->training);
  pipeline::visit_fields(fields, o->augmentation);
  cmd->add_flag("--quiet", o->quiet, "no per-epoch lines");
  cmd->callback([o] { run_train(*o); });
}

}  // namespace csipos::app
