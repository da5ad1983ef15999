// SPDX-License-Identifier: MIT
// csipos fuse --method avg|prob|gauss|gauss-full|nn --pred a.h5 --pred b.h5 ... --out fused.h5
//             [--temperature T] [--refine R] [--fit-pred ta.h5 --fit-pred tb.h5 ... --fit-truth train.h5 [--save-weights W.h5]]
//             [--calibration-pred ha.h5 --calibration-pred hb.h5 ... --calibration-truth train.h5 [--save-calibration C.json]]
#include "commands.h"
#include "field_options.h"
#include "provenance.h"
#include "csipos/io/output_path.h"
#include "csipos/core/error.h"
#include "csipos/fusion/transfer.h"
#include "csipos/pipeline/prediction_fusion.h"
#include "csipos/io/dataset.h"
#include "csipos/eval/variance_calibration.h"
#include "csipos/pipeline/fusion_calibration_file.h"
#include "csipos/io/fusion_weights_file.h"
#include "csipos/io/prediction_file.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <filesystem>
#include <optional>
#include <ranges>

namespace csipos::app {

namespace {

std::vector<io::prediction_file> read_all(const std::vector<std::string>& paths) {
  std::vector<io::prediction_file> out;
  for (const auto& p : paths) out.push_back(io::read_prediction_file(p));
  return out;
}

// Positions of the aligned source rows from the training dataset.
std::vector<double> truth_for(const io::dataset_reader& truth, const std::vector<std::int64_t>& rows,
                              const std::string& pred_name) {
  const auto all = truth.read_positions();
  const auto d = static_cast<std::size_t>(truth.header().num_dims);
  std::vector<double> out;
  out.reserve(rows.size() * d);
  for (const auto row : rows) {
    if (row < 0 || static_cast<std::size_t>(row) >= truth.num_samples()) {
      raise("'{}' refers to row {} of '{}', which has {} rows", pred_name, row, truth.path().string(), truth.num_samples());
    }
    out.insert(out.end(), all.begin() + row * static_cast<std::int64_t>(d), all.begin() + (row + 1) * static_cast<std::int64_t>(d));
  }
  return out;
}

// The maps the rule fuses, read from `files`: groups of `members` consecutive files become each
// group's ensemble mean (pipeline::ensemble_mean), named after the group's first file; then every
// map is refined `refine` times (pipeline::refine_predictions).
struct loaded_maps {
  std::vector<io::prediction_file> files;
  std::vector<std::string> names;
};
loaded_maps load_maps(const std::vector<std::string>& paths, int members, int refine, bool allow_mismatch) {
  if (members < 1) usage("--members {}: must be >= 1", members);
  const auto m = static_cast<std::size_t>(members);
  if (paths.size() % m != 0) usage("--members {}: {} --pred files do not form groups of {}", members, paths.size(), members);
  auto all = read_all(paths);
  if (!allow_mismatch) check_one_source(all, paths);
  // One network's maps twice (the same file, a copy) would count its evidence twice. Ensemble
  // members are other networks: their maps differ.
  for (std::size_t i = 0; i < all.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (all[i].positions_est == all[j].positions_est && all[i].variance == all[j].variance && all[i].probmaps == all[j].probmaps) {
        usage("--pred '{}' and '{}' hold the same predictions: one network's evidence would count twice", paths[j], paths[i]);
      }
    }
  }
  loaded_maps out;
  for (std::size_t g = 0; g < all.size(); g += m) {
    if (m == 1) {
      out.files.push_back(std::move(all[g]));
      out.names.push_back(paths[g]);
    } else {
      out.files.push_back(pipeline::ensemble_mean(std::span<const io::prediction_file>(all).subspan(g, m),
                                              std::span<const std::string>(paths).subspan(g, m)));
      out.names.push_back(fmt::format("{} (+{} seeds)", paths[g], members - 1));
    }
    if (refine != 1) out.files.back() = pipeline::refine_predictions(out.files.back(), refine, out.names.back());
  }
  return out;
}

// NN fusion's layer for the live service, its maps named by their receivers as the agents'
// reports name them: which network each --fit-pred file came from (csipos predict records it).
// The layer's column blocks follow the --fit-pred order, so every --pred file must be the same network.
void save_weights(const std::string& path, const fusion::linear_fusion& nn, const fusion::linear_fusion_report& r,
                  std::span<const io::prediction_file> fit, std::span<const std::string> fit_names,
                  std::span<const io::prediction_file> inputs, std::span<const std::string> names, const io::dataset_reader& truth) {
  if (r.num_validation == 0) raise("--save-weights: {} fit rows leave no held-out rows for the layer's error covariance", r.num_train);
  io::fusion_weights_file w;
  w.num_dims = nn.num_dims();
  for (std::size_t b = 0; b < fit.size(); ++b) {
    if (!fit[b].receiver) {
      raise("--save-weights: '{}' does not say which AP's network made it (a network of every AP, or written before csipos "
            "predict recorded it: predict again)", fit_names[b]);
    }
    const receiver_id& slot = *fit[b].receiver;
    if (inputs[b].receiver != slot) {
      raise("--save-weights: --fit-pred '{}' is {}, its --pred '{}' {}: give both lists in one order", fit_names[b], label(slot),
            names[b], inputs[b].receiver ? label(*inputs[b].receiver) : std::string("of no one AP"));
    }
    if (std::find(w.slots.begin(), w.slots.end(), slot) != w.slots.end()) {
      raise("--save-weights: '{}' and another --fit-pred file are both {}; each map of the layer is another receiver's",
            fit_names[b], label(slot));
    }
    w.slots.push_back(slot);
  }
  w.grid_points = inputs[0].grid_points;
  w.weights.assign(nn.weights().begin(), nn.weights().end());
  w.residual_covariance = r.residual_covariance;
  w.source = truth.path().string();
  w.source_fingerprint = io::dataset_fingerprint(truth);
  w.num_fit_rows = r.num_train + r.num_validation;
  w.best_epoch = r.best_epoch;
  w.averaging_mde_m = r.validation_mde.front();
  w.validation_mde_m = r.validation_mde[static_cast<std::size_t>(r.best_epoch)];
  io::write_fusion_weights_file(path, w);
  fmt::print("nn fusion: wrote the layer ({} maps: {}) to '{}'\n", w.slots.size(),
             fmt::join(w.slots | std::views::transform([](const receiver_id& s) { return label(s); }), "; "),
             path);
}

// The rule's calibration: the networks' held-back rows (csipos predict --held-back) fused as the
// --pred files are, their fixes' variances against the truths. Each calibration file must be of
// its --pred file's network, stating its covariance alike (the same variance scale): the fit is of
// the fused covariance the --pred files give.
fusion::rule_calibration fit_rule_calibration(fusion::method rule, const fusion::fuse_context& context, const loaded_maps& inputs,
                                              const loaded_maps& held, const std::vector<std::string>& held_paths,
                                              const io::dataset_reader& truth, bool allow_mismatch, pipeline::fusion_calibration_file& file) {
  if (held.files.size() != inputs.files.size()) {
    usage("--calibration-pred: {} files for {} --pred files; give each network's held-back predictions, in the --pred order",
          held_paths.size(), inputs.names.size() * held_paths.size() / std::max<std::size_t>(held.names.size(), 1));
  }
  fusion::rule_calibration c{.rule = rule, .temperature = context.conflation.temperature, .receivers = {}, .inputs_calibrated = true,
                             .calibration = {}};
  for (std::size_t b = 0; b < held.files.size(); ++b) {
    const auto& h = held.files[b];
    const auto& p = inputs.files[b];
    if (h.receiver != p.receiver) {
      raise("--calibration-pred '{}' is {}, its --pred '{}' {}: give both lists in one order", held.names[b],
            h.receiver ? label(*h.receiver) : std::string("of no one AP"), inputs.names[b],
            p.receiver ? label(*p.receiver) : std::string("of no one AP"));
    }
    if (!h.held_back) {
      raise("--calibration-pred '{}' is not of rows a model held back from training: a rule calibrated on rows its networks "
            "learned would state ellipses far too small (csipos predict --held-back writes them)", held.names[b]);
    }
    if (!h.receiver) {
      raise("--calibration-pred '{}' does not say which AP's network made it (a network of every AP, or written before csipos "
            "predict recorded it): the calibration names the receivers it holds for", held.names[b]);
    }
    if (h.variance_scale != p.variance_scale) {
      raise("--calibration-pred '{}' states its variances x {:g}, its --pred '{}' x {:g}: predict both with one model and one "
            "covariance (calibrated, or both --raw-covariance)", held.names[b], h.variance_scale, inputs.names[b], p.variance_scale);
    }
    c.receivers.push_back(*h.receiver);
    c.inputs_calibrated = c.inputs_calibrated && h.variance_scale != 1.0;
  }
  const auto fused = pipeline::fuse_predictions(held.files, rule, context).predictions;
  check_same_source(held.files[0], held_paths[0], truth, allow_mismatch);
  const auto positions = truth_for(truth, fused.source_rows, held_paths[0]);
  c.calibration = eval::fit_variance_calibration(fused.positions_est, positions, fused.variance, fused.num_dims);
  if (!c.calibration.fitted()) {
    raise("--calibration-pred: {} shared held-back rows fit no calibration (at least {} are needed, and a level's distances must "
          "not all be zero)", fused.num_rows, eval::min_calibration_rows);
  }
  file.source = truth.path().string();
  file.source_fingerprint = io::dataset_fingerprint(truth);
  const auto pct = [](const std::vector<double>& v) { return fmt::format("{:.1f} / {:.1f} / {:.1f} %", 100 * v[0], 100 * v[1], 100 * v[2]); };
  const auto& k = c.calibration;
  fmt::print("calibration: {} held-back rows fused alike; the rule's 50 / 90 / 95 % ellipses held {}; covariance x {:.3g} (its "
             "ellipses {}); calibrated ellipses x {:.3g} / {:.3g} / {:.3g} of the fused covariance's: {}\n",
             k.num_rows, pct(k.raw_covered), k.variance_scale, pct(k.gaussian_covered), k.level_scales[0], k.level_scales[1],
             k.level_scales[2], pct(k.calibrated_covered));
  return c;
}

}  // namespace

void add_fuse_command(CLI::App& app) {
  struct options {
    std::string method = "gauss", out, fit_truth, save_weights, calibration_truth, save_calibration;
    std::vector<std::string> preds, fit_preds, calibration_preds;
    double temperature = 1.0;
    bool allow_mismatch = false;
    int refine = 1, members = 1;
    fusion::linear_fusion_config nn;
  };
  auto o = std::make_shared<options>();
  auto* cmd = app.add_subcommand("fuse", "fuse the probability maps of several networks (section IV)");
  cmd->add_option("--method", o->method, "avg (averaging), prob (probability conflation), gauss (Gaussian conflation), nn (NN fusion) "
                  "or gauss-full (Gaussian conflation with each map's full covariance; beyond the paper)")
      ->capture_default_str();
  cmd->add_option("--pred", o->preds, "predictions file of one network (repeat: one per AP/TX)")->required();
  cmd->add_option("--out", o->out, "fused predictions file to write")->required();
  cmd->add_option("--temperature", o->temperature, "prob: temper the product, p^(1/T) (1: the paper's conflation)")
      ->capture_default_str()
      ->check(range_check({.min = 0.0, .max = 1e6, .min_open = true}));  // conflation_config's own bound, as a flag
  cmd->add_option("--refine", o->refine,
                  "interpolate every map onto a grid R times finer before fusing (beyond the paper; regular grids)")
      ->capture_default_str()
      ->check(CLI::Range(1, 16));
  cmd->add_option("--members", o->members,
                  "test-time ensemble: the --pred files come in groups of N seeds of one network; each group's "
                  "maps are averaged before the rule")
      ->capture_default_str();
  cmd->add_option("--fit-pred", o->fit_preds, "nn: the same networks' predictions on the training set (same order as --pred)");
  cmd->add_option("--fit-truth", o->fit_truth, "nn: the training dataset (ground truth for --fit-pred)");
  cmd->add_option("--epochs", o->nn.epochs, "nn: training epochs")->capture_default_str();
  cmd->add_option("--lr", o->nn.learning_rate, "nn: Adam step size")->capture_default_str();
  cmd->add_option("--batch", o->nn.batch_size, "nn: rows per step")->capture_default_str();
  cmd->add_option("--val-fraction", o->nn.validation_fraction,
                  "nn: share of the --fit rows held out to pick the epoch (averaging included)")
      ->capture_default_str();
  cmd->add_option("--save-weights", o->save_weights,
                  "nn: also write the trained layer, for csipos fusion-service --method nn --nn-weights")
      ->check(output_file_name());
  cmd->add_option("--calibration-pred", o->calibration_preds,
                  "the same networks' held-back rows (csipos predict --held-back; same order as --pred): calibrate the rule's "
                  "covariance on them fused alike, and state it in --out");
  cmd->add_option("--calibration-truth", o->calibration_truth, "the training dataset (ground truth for --calibration-pred)");
  cmd->add_option("--save-calibration", o->save_calibration,
                  "also write the rule's calibration, for csipos fusion-service --calibration")
      ->check(output_file_name());
  cmd->add_flag("--allow-mismatch", o->allow_mismatch, "fuse even predictions made on different datasets");
  cmd->callback([o, cmd] {
    if (cmd->count("--temperature") > 0 && o->method != "prob") usage("--temperature tempers probability conflation: it is for --method prob");
    // The layer's data and recipe do nothing for the other rules: given, they were meant for nn.
    for (const char* flag : {"--fit-pred", "--fit-truth", "--epochs", "--lr", "--batch", "--val-fraction"}) {
      if (cmd->count(flag) > 0 && o->method != "nn") usage("{} trains NN fusion's layer: it is for --method nn, not {}", flag, o->method);
    }
    std::vector<std::filesystem::path> all_inputs(o->preds.begin(), o->preds.end());
    all_inputs.insert(all_inputs.end(), o->fit_preds.begin(), o->fit_preds.end());
    if (!o->fit_truth.empty()) all_inputs.emplace_back(o->fit_truth);
    all_inputs.insert(all_inputs.end(), o->calibration_preds.begin(), o->calibration_preds.end());
    if (!o->calibration_truth.empty()) all_inputs.emplace_back(o->calibration_truth);
    io::check_output_path(o->out, all_inputs, io::output_kind::predictions);
    const bool calibrating = !o->calibration_preds.empty() || !o->calibration_truth.empty() || !o->save_calibration.empty();
    if (calibrating) {
      // NN fusion's covariance is its layer's error on the rows held out from its own fit: those
      // rows are the networks' held-back ones already (give them as --fit-pred).
      if (o->method == "nn") usage("--calibration-pred is for the rules on the networks' covariances; NN fusion states its layer's error on its held-out --fit-pred rows");
      if (o->calibration_preds.empty() || o->calibration_truth.empty()) {
        usage("calibrating the rule needs --calibration-pred (one per --pred) and --calibration-truth");
      }
      if (!o->save_calibration.empty()) {
        // The live service fuses the agents' maps as they come: one network per (AP, TX), unrefined.
        if (o->members != 1 || o->refine != 1) usage("--save-calibration: the fusion service fuses single networks' own maps; drop --members / --refine");
        if (std::filesystem::path(o->save_calibration).lexically_normal() == std::filesystem::path(o->out).lexically_normal()) {
          usage("--save-calibration '{}' is also --out", o->save_calibration);
        }
        auto with_out = all_inputs;
        with_out.emplace_back(o->out);
        io::check_output_path(o->save_calibration, with_out, io::output_kind::fusion_calibration);
      }
    }
    if (!o->save_weights.empty()) {
      if (o->method != "nn") usage("--save-weights is for --method nn (the other rules have no weights)");
      // The live service fuses the agents' maps as they come: one network per (AP, TX), unrefined.
      if (o->members != 1 || o->refine != 1) usage("--save-weights: the fusion service fuses single networks' own maps; drop --members / --refine");
      if (o->save_weights == o->out) usage("--save-weights '{}' is also --out", o->save_weights);
      if (o->nn.validation_fraction == 0) usage("--save-weights needs held-out rows (--val-fraction > 0): the service's fixes carry the layer's error covariance on them");
      io::check_output_path(o->save_weights, all_inputs, io::output_kind::fusion_weights);
    }
    const auto rule = fusion::method_from_string(o->method);
    fusion::fuse_context context;
    context.conflation.temperature = o->temperature;
    fusion::validate(context.conflation);
    const auto loaded = load_maps(o->preds, o->members, o->refine, o->allow_mismatch);
    const auto& [inputs, names] = loaded;
    pipeline::check_fusable(inputs, names, rule);
    // The conflations multiply or weigh each receiver's evidence: two networks of one (seeds of
    // one AP and TX antenna) would count it twice, as if another AP agreed. Seeds go in as one
    // (--members); averaging them, or NN fusion's trained weights, count nothing twice.
    if (fusion::weighs_evidence(rule)) {
      for (std::size_t i = 0; i < inputs.size(); ++i) {
        for (std::size_t j = 0; j < i; ++j) {
          if (inputs[i].receiver && inputs[j].receiver && *inputs[i].receiver == *inputs[j].receiver) {
            usage("--pred '{}' and '{}' are both {}: {} would count one receiver's evidence twice (give seeds of one network with --members)",
                  names[j], names[i], label(*inputs[i].receiver), fusion::paper_label(rule));
          }
        }
      }
    }
    std::optional<fusion::linear_fusion> nn;
    std::vector<double> nn_covariance;  // the fixes' covariance: the layer's error on its held-out rows
    if (rule == fusion::method::nn_fusion) {
      if (o->fit_preds.size() != o->preds.size() || o->fit_truth.empty()) {
        usage("--method nn needs --fit-truth and one --fit-pred per --pred ({} given, {} needed)", o->fit_preds.size(),
              o->preds.size());
      }
      fusion::validate(o->nn);
      const auto [fit, fit_names] = load_maps(o->fit_preds, o->members, o->refine, o->allow_mismatch);
      pipeline::check_fusable(fit, fit_names, rule);
      if (fit[0].grid_points != inputs[0].grid_points) raise("'{}' and '{}' have different grids", o->fit_preds[0], o->preds[0]);
      const auto rows = pipeline::align_rows(fit);
      const io::dataset_reader truth(o->fit_truth);
      check_same_source(fit[0], o->fit_preds[0], truth, o->allow_mismatch);  // the fit maps' own ground truth
      const auto positions = truth_for(truth, rows.source_rows, o->fit_preds[0]);
      nn = fusion::linear_fusion::averaging(inputs[0].grid_points, inputs[0].num_dims, inputs.size());
      const auto r = nn->train(pipeline::stacked_maps(fit, rows), positions, rows.source_rows.size(), o->nn);
      const std::string held_out =
          r.num_validation == 0
              ? std::string("no held-out rows, the last epoch kept")
              : fmt::format("on {} held-out rows {:.2f} cm (averaging) -> {:.2f} cm, kept epoch {}{}", r.num_validation,
                            100 * r.validation_mde.front(), 100 * r.validation_mde[static_cast<std::size_t>(r.best_epoch)],
                            r.best_epoch, r.best_epoch == 0 ? " (averaging: training did not help)" : "");
      fmt::print("nn fusion: trained on {} rows for {} epochs; training MDE {:.2f} cm -> {:.2f} cm; {}\n", r.num_train,
                 o->nn.epochs, 100 * r.train_mde.front(), 100 * r.train_mde.back(), held_out);
      if (!o->save_weights.empty()) save_weights(o->save_weights, *nn, r, fit, fit_names, inputs, names, truth);
      nn_covariance = r.residual_covariance;
    }
    context.nn = nn ? &*nn : nullptr;
    context.nn_covariance = nn_covariance;
    pipeline::fusion_calibration_file calibration_file;
    if (calibrating) {
      const auto held = load_maps(o->calibration_preds, o->members, o->refine, o->allow_mismatch);
      pipeline::check_fusable(held.files, held.names, rule);
      const io::dataset_reader truth(o->calibration_truth);
      calibration_file.calibration =
          fit_rule_calibration(rule, context, loaded, held, o->calibration_preds, truth, o->allow_mismatch, calibration_file);
    }
    auto fused = pipeline::fuse_predictions(inputs, rule, context);
    if (calibrating) {
      const auto& c = calibration_file.calibration.calibration;
      eval::calibrate(c, fused.predictions.variance);
      fused.predictions.variance_scale = c.variance_scale;
    }
    if (o->members > 1) {
      fused.predictions.method = fmt::format("{} NN ({} seeds each), {}", inputs.size(), o->members, fusion::paper_label(rule));
    }
    fused.predictions.model = fmt::format("{}", fmt::join(o->preds, ","));
    fused.predictions.source = inputs[0].source;
    fused.predictions.source_fingerprint = inputs[0].source_fingerprint;
    fused.predictions.fingerprint_version = inputs[0].fingerprint_version;
    io::write_prediction_file(o->out, fused.predictions);
    if (calibrating && !o->save_calibration.empty()) {  // after --out: a failed --out leaves neither
      pipeline::write_fusion_calibration_file(o->save_calibration, calibration_file);
      fmt::print("calibration: wrote the rule's calibration to '{}'\n", o->save_calibration);
    }
    std::size_t fewest = inputs[0].num_rows;
    for (const auto& p : inputs) fewest = std::min(fewest, p.num_rows);
    fmt::print("fused {} networks' estimates with {} on {} shared rows ({} rows in the smallest input){}; {} reals per sample to the "
               "central processor; wrote '{}'\n",
               inputs.size(), fusion::paper_label(rule), fused.predictions.num_rows, fewest,
               fusion::gives_map(rule)
                   ? fmt::format(", {} with disjoint maps (floor rule)", fused.num_floored)
                   : std::string{},
               fusion::transfer_reals(rule, inputs[0].num_grid_points, inputs.size(), inputs[0].num_dims), o->out);
  });
}

}  // namespace csipos::app
