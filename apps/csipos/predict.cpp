// SPDX-License-Identifier: MIT
// csipos predict --model model.ckpt --in test.h5 --out pred.h5 [--held-back] [--raw-covariance]
#include "commands.h"
#include "csipos/core/error.h"
#include "csipos/experiment/method.h"
#include "csipos/io/output_path.h"
#include "csipos/model/checkpoint.h"
#include "csipos/model/model.h"

#include <fmt/format.h>

#include <chrono>

namespace csipos::app {

void add_predict_command(CLI::App& app) {
  struct options {
    std::string model, in, out;
    int threads = 0;
    bool allow_mismatch = false, raw_covariance = false, held_back = false;
  };
  auto o = std::make_shared<options>();
  auto* cmd = add_sibling_subcommand(app, "predict");
  cmd->add_option("--model", o->model, "checkpoint from csipos train")->required();
  cmd->add_option("--in", o->in, "dataset")->required();
  cmd->add_option("--out", o->out, "predictions file to write")->required();
  cmd->add_option("--threads", o->threads, "threads (default: all cores)");
  cmd->add_flag("--allow-mismatch", o->allow_mismatch, "predict on a dataset of another scenario or target area");
  cmd->add_flag("--held-back", o->held_back,
                "predict only the rows the model held back from training (--in: its training set): what csipos fuse "
                "--save-calibration calibrates a fusion rule on");
  cmd->add_flag("--raw-covariance", o->raw_covariance,
                "state each map's own variance, not the model's calibrated one (docs/fusion.md, \"Calibrated covariances\")");
  cmd->callback([o] {
    const auto start = std::chrono::steady_clock::now();
    const std::filesystem::path inputs[] = {o->model, o->in};
    io::check_output_path(o->out, inputs, io::output_kind::predictions);
    const auto m = model::load_model(o->model);
    const io::dataset_reader reader(o->in);
    model::check_compatible(m, reader);  // a structural mismatch first: it is never allowed
    if (!o->allow_mismatch) {
      try {
        model::check_same_room(m, reader);
      } catch (const error& e) {
        raise("{}; --allow-mismatch to predict anyway", e.what());
      }
    }
    const auto stated = o->raw_covariance ? model::stated_covariance::raw : model::stated_covariance::calibrated;
    auto p = o->held_back ? model::predict_held_back(m, reader, thread_count(o->threads), stated)
                          : model::predict(m, reader, thread_count(o->threads), stated);
    p.model = o->model;
    p.method = experiment::network_label(pipeline::named_selection(m.spec.input, reader.header(), o->in));
    io::write_prediction_file(o->out, p);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const std::string covariance = p.variance.empty()                ? std::string()
                                   : o->raw_covariance               ? std::string(", the maps' raw variances")
                                   : m.calibration.fitted()          ? fmt::format(", variances calibrated x {:.3g}", p.variance_scale)
                                                                     : std::string(", variances uncalibrated (the model has no calibration)");
    fmt::print("predicted {} {}rows of '{}' ({} dropped) with '{}' in {:.2f} s{}; wrote '{}'\n", p.num_rows,
               o->held_back ? "held-back " : "", o->in,
               p.num_dropped, o->model, s, covariance, o->out);
  });
}

}  // namespace csipos::app
