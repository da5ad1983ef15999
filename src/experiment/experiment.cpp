// SPDX-License-Identifier: MIT
#include "csipos/experiment/experiment.h"

#include "csipos/core/check.h"
#include "csipos/core/error.h"
#include "csipos/pipeline/prediction_fusion.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <memory>

namespace csipos::experiment {

using model::model_spec;
using model::trained_model;

std::vector<std::string> suite_names() {
  return {"multi-antenna", "multi-point", "multi-point-multi-antenna", "compare", "grid-sweep"};
}

std::vector<std::string> expand_suites(const std::vector<std::string>& names) {
  std::vector<std::string> out;
  const auto known = suite_names();
  for (const auto& n : names) {
    if (n == "paper") {
      for (const auto& s : known) {
        if (std::find(out.begin(), out.end(), s) == out.end()) out.push_back(s);
      }
      continue;
    }
    if (std::find(known.begin(), known.end(), n) == known.end()) {
      raise("unknown suite '{}'; must be one of {}, or paper", n, fmt::join(known, ", "));
    }
    if (std::find(out.begin(), out.end(), n) == out.end()) out.push_back(n);
  }
  return out;
}

std::vector<std::string> suites_for(const io::dataset_header& h) {
  std::vector<std::string> out;
  const bool multi_tx = h.aps[0].num_tx >= 2, multi_ap = h.aps.size() >= 2;
  if (multi_ap && multi_tx) return {"multi-point-multi-antenna"};
  if (multi_ap) return {"multi-point"};
  if (multi_tx) return {"multi-antenna"};
  return {"compare"};
}

namespace {

using clock_type = std::chrono::steady_clock;

double seconds_since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}

// One trained network with its predictions on the test set (and, for NN fusion, on the
// training set).
struct trained_net {
  std::unique_ptr<trained_model> model;
  std::string label;
  io::prediction_file test, train;
  bool has_train = false;
  double train_s = 0.0, infer_s = 0.0;
};

std::string net_label(const model_spec& s) {
  const auto& in = s.input;
  if (in.stacked()) return "1 NN, stacked features";
  return in.tx ? fmt::format("1 NN, AP{} TX{}", *in.ap + 1, *in.tx + 1) : fmt::format("1 NN, AP{}", *in.ap + 1);
}

class runner {
 public:
  runner(const io::dataset_reader& train, const io::dataset_reader& test, const experiment_config& c,
         const std::function<void(const std::string&)>& progress)
      : train_(train), test_(test), config_(c), progress_(progress) {
    truth_ = test.read_positions();
    train_truth_ = train.read_positions();
    d_ = static_cast<std::size_t>(test.header().num_dims);
  }

  experiment_report& report() { return report_; }

  void run_suite(const std::string& suite) {
    if (suite == "compare") return run_compare();
    if (suite == "grid-sweep") return run_grid_sweep();
    const auto& h = train_.header();
    const int num_aps = static_cast<int>(h.aps.size()), num_tx = h.aps[0].num_tx;
    std::vector<model_spec> parts;
    model_spec stacked = spec(features::feature_type::autocorr, 0, std::nullopt, nn::output_kind::probmap);
    if (suite == "multi-antenna") {
      if (num_tx < 2) raise("suite multi-antenna needs >= 2 TX antennas; '{}' has {}", train_.path().string(), num_tx);
      for (int m = 0; m < num_tx; ++m) parts.push_back(spec(features::feature_type::autocorr, 0, m, nn::output_kind::probmap));
    } else if (suite == "multi-point") {
      if (num_aps < 2) raise("suite multi-point needs >= 2 APs; '{}' has {}", train_.path().string(), num_aps);
      for (int b = 0; b < num_aps; ++b) parts.push_back(spec(features::feature_type::autocorr, b, 0, nn::output_kind::probmap));
      stacked.input.ap.reset();
      stacked.input.tx = 0;
    } else {
      if (num_aps < 2 || num_tx < 2) {
        raise("suite multi-point-multi-antenna needs >= 2 APs with >= 2 TX antennas; '{}' has {} x {}",
              train_.path().string(), num_aps, num_tx);
      }
      for (int b = 0; b < num_aps; ++b) {
        for (int m = 0; m < num_tx; ++m) parts.push_back(spec(features::feature_type::autocorr, b, m, nn::output_kind::probmap));
      }
      stacked.input.ap.reset();
    }
    const std::size_t first = report_.methods.size();
    for (const auto& p : parts) add_single(suite, p, net_label(p), false);
    add_single(suite, stacked, "1 NN, stacked features", false);
    for (const auto m : {fusion::method::averaging, fusion::method::probability_conflation,
                         fusion::method::gaussian_conflation, fusion::method::nn_fusion}) {
      add_fused(suite, parts, m, false);
    }
    add_beyond_paper(suite, parts, false);
    add_example(suite, parts);
    if (!config_.invariant_extra) return;
    // The suite's best method (lowest mean) recomputed with the offset-invariant features.
    std::size_t best = first;
    for (std::size_t i = first; i < report_.methods.size(); ++i) {
      if (report_.methods[i].extra) continue;
      if (report_.methods[i].summary.mean_m < report_.methods[best].summary.mean_m) best = i;
    }
    const std::string best_name = report_.methods[best].name;
    const auto invariant = [this](model_spec s) {
      s.input.features.type = features::feature_type::autocorr_freq;
      s.input.features.compact = config_.base.input.features.compact;
      return s;
    };
    if (best_name.find(" NN, ") != std::string::npos && best_name.rfind("1 NN", 0) != 0) {
      std::vector<model_spec> inv;
      for (const auto& p : parts) inv.push_back(invariant(p));
      // Every fusion rule on the invariant networks: once trained, fusing them costs little.
      for (const auto m : {fusion::method::averaging, fusion::method::probability_conflation,
                           fusion::method::gaussian_conflation, fusion::method::nn_fusion}) {
        add_fused(suite, inv, m, true);
      }
      add_beyond_paper(suite, inv, true);
    } else if (best_name == "1 NN, stacked features") {
      add_single(suite, invariant(stacked), best_name, true);
    } else {
      for (const auto& p : parts) {
        if (net_label(p) == best_name) add_single(suite, invariant(p), best_name, true);
      }
    }
  }

 private:
  model_spec spec(features::feature_type type, std::optional<int> ap, std::optional<int> tx, nn::output_kind output) const {
    model_spec s = config_.base;
    s.input.features.type = type;
    // The compact half exists for the autocorrelations only (beamspace has no redundancy).
    s.input.features.compact = config_.base.input.features.compact && type != features::feature_type::beamspace;
    s.input.ap = ap;
    s.input.tx = tx;
    s.network.output = output;
    return s;
  }

  static std::string key_of(const model_spec& s) {
    return fmt::format("{}|{}|{}|{}|{}|{}", features::to_string(s.input.features.type), s.input.ap.value_or(-1),
                       s.input.tx.value_or(-1),
                       nn::to_string(s.network.output), fmt::join(s.grid.counts, "x"), s.grid.file);
  }

  trained_net& net(const model_spec& s, bool need_train_predictions) {
    const auto key = key_of(s);
    auto it = nets_.find(key);
    if (it == nets_.end()) {
      trained_net n;
      n.label = net_label(s);
      say(fmt::format("training {} ({} features, {})", n.label, features::to_string(s.input.features.type),
                      nn::to_string(s.network.output)));
      auto t0 = clock_type::now();
      n.model = std::make_unique<trained_model>(model::train_model(train_, s));
      n.train_s = seconds_since(t0);
      t0 = clock_type::now();
      n.test = model::predict(*n.model, test_, config_.threads);
      n.infer_s = seconds_since(t0);
      const auto& rep = n.model->report;
      say(rep.num_validation == 0
              ? fmt::format("  trained in {:.1f} s (all rows, last epoch {})", n.train_s, rep.best_epoch)
              : fmt::format("  trained in {:.1f} s (best epoch {}, validation {:.2f} cm)", n.train_s, rep.best_epoch,
                            100 * rep.best_validation_mean_m));
      it = nets_.emplace(key, std::move(n)).first;
    }
    if (need_train_predictions && !it->second.has_train) {
      it->second.train = model::predict(*it->second.model, train_, config_.threads);
      it->second.has_train = true;
    }
    return it->second;
  }

  method_result measure(const std::string& suite, const std::string& name, const io::prediction_file& p,
                        const std::string& features, bool extra) {
    method_result r;
    r.suite = suite;
    r.name = name;
    r.features = features;
    r.extra = extra;
    r.rows = p.source_rows;
    r.estimates = p.positions_est;
    std::vector<double> truth(p.num_rows * d_);
    for (std::size_t i = 0; i < p.num_rows; ++i) {
      std::copy_n(truth_.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(p.source_rows[i]) * d_), d_,
                  truth.begin() + static_cast<std::ptrdiff_t>(i * d_));
    }
    r.errors = eval::distance_errors(p.positions_est, truth, static_cast<int>(d_));
    r.summary = eval::summarise(r.errors);
    return r;
  }

  // Prints the row's errors and adds it to the report.
  void keep(method_result r) {
    say(fmt::format("  {:<44} mean {:6.2f} cm  median {:6.2f} cm  p95 {:6.2f} cm", r.name, 100 * r.summary.mean_m,
                    100 * r.summary.median_m, 100 * r.summary.p95_m));
    report_.methods.push_back(std::move(r));
  }

  void add_single(const std::string& suite, const model_spec& s, const std::string& name, bool extra) {
    auto& n = net(s, false);
    auto r = measure(suite, name, n.test,
                     features::to_string(s.input.features.type), extra);
    if (extra) r.name += " [offset-invariant features]";
    r.train_s = n.train_s;
    r.infer_us_per_sample = 1e6 * n.infer_s / static_cast<double>(std::max<std::size_t>(1, n.test.num_rows));
    // Features travel to the central processor when one network sees all of them.
    r.transfer_reals = s.input.stacked() ? n.model->model.num_features() : d_;
    keep(std::move(r));
  }

  // Beyond the paper, on the same networks (docs/fusion.md): tempered conflation
  // p ~ prod p_b^(1/T), conflation of the maps refined onto a 4x finer grid (both remedies for
  // the snapping of sharp products onto grid points), and Gaussian conflation with each map's
  // full covariance.
  void add_beyond_paper(const std::string& suite, const std::vector<model_spec>& parts, bool invariant) {
    std::vector<double> temperatures{2.0};
    if (parts.size() > 2) temperatures.push_back(static_cast<double>(parts.size()));  // geometric mean
    for (const double t : temperatures) add_fused(suite, parts, fusion::method::probability_conflation, true, t, 1, invariant);
    add_fused(suite, parts, fusion::method::probability_conflation, true, 1.0, 4, invariant);
    add_fused(suite, parts, fusion::method::gaussian_conflation_full, true, 1.0, 1, invariant);
  }

  void add_fused(const std::string& suite, const std::vector<model_spec>& parts, fusion::method m, bool extra,
                 double temperature = 1.0, int refine = 1, bool invariant = true) {
    const bool nn_fusion = m == fusion::method::nn_fusion;
    std::vector<io::prediction_file> inputs, fit;
    double train_s = 0.0, infer_s = 0.0;
    // Refinement runs at the central processor on the maps the APs sent: it adds to the fusion's
    // time, not to the reals sent (K per map, the networks' own grid).
    std::size_t sent_k = 0;
    for (const auto& p : parts) {
      auto& n = net(p, nn_fusion);
      sent_k = n.test.num_grid_points;
      const auto t_refine = clock_type::now();
      inputs.push_back(pipeline::refine_predictions(n.test, refine, n.label));
      infer_s += seconds_since(t_refine);
      if (nn_fusion) fit.push_back(pipeline::refine_predictions(n.train, refine, n.label));
      train_s += n.train_s;
      infer_s += n.infer_s;
    }
    std::optional<fusion::linear_fusion> weights;
    auto t0 = clock_type::now();
    if (nn_fusion) {
      const auto rows = pipeline::align_rows(fit);
      std::vector<double> positions;
      positions.reserve(rows.source_rows.size() * d_);
      for (const auto row : rows.source_rows) {
        const auto begin = train_truth_.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(row) * d_);
        positions.insert(positions.end(), begin, begin + static_cast<std::ptrdiff_t>(d_));
      }
      weights = fusion::linear_fusion::averaging(inputs[0].grid_points, inputs[0].num_dims, inputs.size());
      weights->train(pipeline::stacked_maps(fit, rows), positions, rows.source_rows.size(), {});
      train_s += seconds_since(t0);
    }
    t0 = clock_type::now();
    fusion::fuse_options options;
    options.method = m;
    options.conflation.temperature = temperature;
    const auto fused = pipeline::fuse_predictions(inputs, options, weights ? &*weights : nullptr);
    infer_s += seconds_since(t0);
    auto r = measure(suite, fused.predictions.method, fused.predictions,
                     features::to_string(parts[0].input.features.type), extra);
    if (temperature != 1.0) r.name += fmt::format(", tempered T = {:g}", temperature);
    if (refine != 1) r.name += fmt::format(", maps refined x{}", refine);
    if (extra && invariant) r.name += " [offset-invariant features]";
    r.train_s = train_s;
    r.infer_us_per_sample = 1e6 * infer_s / static_cast<double>(std::max<std::size_t>(1, r.rows.size()));
    r.transfer_reals = fusion::transfer_reals(m, sent_k, inputs.size(), inputs[0].num_dims);
    keep(std::move(r));
  }

  // The test sample in the middle of the test path: each network's map and their conflation.
  void add_example(const std::string& suite, const std::vector<model_spec>& parts) {
    std::vector<io::prediction_file> inputs;
    std::vector<std::string> names;
    for (const auto& p : parts) {
      inputs.push_back(net(p, false).test);
      names.push_back(net_label(p));
    }
    const auto rows = pipeline::align_rows(inputs);
    if (rows.source_rows.empty()) return;
    const std::size_t i = rows.source_rows.size() / 2;
    example_maps e;
    e.suite = suite;
    e.row = rows.source_rows[i];
    e.truth.assign(truth_.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(e.row) * d_),
                   truth_.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(e.row) * d_ + d_));
    e.grid_points = inputs[0].grid_points;
    e.grid_shape = net(parts[0], false).model->grid.shape;
    const std::size_t k = inputs[0].num_grid_points;
    const auto stacked = pipeline::stacked_maps(inputs, rows);
    for (std::size_t b = 0; b < inputs.size(); ++b) {
      e.names.push_back(names[b]);
      e.maps.emplace_back(stacked.begin() + static_cast<std::ptrdiff_t>((i * inputs.size() + b) * k),
                          stacked.begin() + static_cast<std::ptrdiff_t>((i * inputs.size() + b + 1) * k));
    }
    std::vector<float> fused(k);
    fusion::conflate_maps(std::span<const float>(stacked).subspan(i * inputs.size() * k, inputs.size() * k),
                          inputs.size(), {}, fused);
    e.names.push_back(fmt::format("{} NN, prob. conflation", inputs.size()));
    e.maps.push_back(std::move(fused));
    report_.examples.push_back(std::move(e));
  }

  void run_compare() {
    using features::feature_type;
    const std::pair<feature_type, const char*> kinds[] = {{feature_type::beamspace, "conventional"},
                                                         {feature_type::autocorr, "our"}};
    for (const auto& [type, label] : kinds) {
      for (const auto output : {nn::output_kind::coords, nn::output_kind::probmap}) {
        const auto s = spec(type, 0, std::nullopt, output);
        add_single("compare", s,
                   fmt::format("{} features, {}", label, output == nn::output_kind::probmap ? "probability map" : "coordinates"),
                   false);
      }
    }
    if (config_.invariant_extra) {
      for (const auto output : {nn::output_kind::coords, nn::output_kind::probmap}) {
        add_single("compare", spec(feature_type::autocorr_freq, 0, std::nullopt, output),
                   output == nn::output_kind::probmap ? "our features, probability map" : "our features, coordinates", true);
      }
    }
  }

  void run_grid_sweep() {
    for (const int k : config_.sweep_counts) {
      auto s = spec(features::feature_type::autocorr, 0, std::nullopt, nn::output_kind::probmap);
      s.grid.counts.assign(d_, k);
      s.grid.file.clear();
      add_single("grid-sweep", s, fmt::format("K = {} ({} points)", k, static_cast<int>(std::pow(k, static_cast<double>(d_)))), false);
    }
  }

  void say(const std::string& line) const {
    if (progress_) progress_(line);
  }

  const io::dataset_reader& train_;
  const io::dataset_reader& test_;
  const experiment_config& config_;
  std::function<void(const std::string&)> progress_;
  std::vector<double> truth_, train_truth_;
  std::size_t d_ = 2;
  std::map<std::string, trained_net> nets_;
  experiment_report report_;
};

}  // namespace

experiment_report run_experiment(const io::dataset_reader& train, const io::dataset_reader& test,
                                 const experiment_config& config,
                                 const std::function<void(const std::string&)>& progress) {
  const auto t0 = clock_type::now();
  const auto& h = train.header();
  if (test.header().num_dims != h.num_dims || test.header().aps.size() != h.aps.size()) {
    raise("'{}' and '{}' do not match: {} and {} APs, {}-D and {}-D positions", train.path().string(),
          test.path().string(), h.aps.size(), test.header().aps.size(), h.num_dims, test.header().num_dims);
  }
  runner r(train, test, config, progress);
  auto& rep = r.report();
  rep.scenario = h.scenario.empty() ? train.path().stem().string() : h.scenario;
  rep.train_file = train.path().string();
  rep.test_file = test.path().string();
  rep.num_train = train.num_samples();
  rep.num_test = test.num_samples();
  rep.grid = config.base.grid.counts;
  rep.num_dims = h.num_dims;
  rep.test_positions = test.read_positions();
  rep.suites = expand_suites(config.suites);
  // "paper" keeps only what the data supports; a suite named explicitly must be supported.
  const bool everything = std::find(config.suites.begin(), config.suites.end(), "paper") != config.suites.end();
  if (everything) {
    const bool multi_tx = h.aps[0].num_tx >= 2, multi_ap = h.aps.size() >= 2;
    std::erase_if(rep.suites, [&](const std::string& s) {
      return (s == "multi-antenna" && !multi_tx) || (s == "multi-point" && !multi_ap) ||
             (s == "multi-point-multi-antenna" && !(multi_tx && multi_ap));
    });
  }
  for (std::size_t i = 0; i < rep.suites.size(); ++i) {
    if (progress) progress(fmt::format("suite {} ({} of {})", rep.suites[i], i + 1, rep.suites.size()));
    r.run_suite(rep.suites[i]);
  }
  rep.elapsed_s = seconds_since(t0);
  return rep;
}

}  // namespace csipos::experiment
