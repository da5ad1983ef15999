// SPDX-License-Identifier: MIT
#include "csipos/experiment/experiment.h"

#include "csipos/core/check.h"
#include "csipos/core/error.h"
#include "csipos/core/fields.h"
#include "csipos/fusion/position_tracker.h"
#include "csipos/model/held_back_rows.h"
#include "csipos/pipeline/prediction_fusion.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <iterator>
#include <chrono>
#include <deque>
#include <map>
#include <numeric>
#include <memory>

namespace csipos::experiment {

using model::model_spec;
using model::trained_model;

void validate(const experiment_config& config) {
  field_validator v("experiment_config");
  visit_fields(v, config);
}

std::vector<suite> suites_for(const io::dataset_header& h) {
  const bool multi_tx = h.aps[0].num_tx >= 2, multi_ap = h.aps.size() >= 2;
  if (multi_ap && multi_tx) return {suite::multi_point_multi_antenna};
  if (multi_ap) return {suite::multi_point};
  if (multi_tx) return {suite::multi_antenna};
  return {suite::compare};
}

void set_suites(experiment_config& config, const std::vector<std::string>& names) {
  std::vector<suite> out;
  bool paper = false;
  const auto add = [&out](suite s) {
    if (std::find(out.begin(), out.end(), s) == out.end()) out.push_back(s);
  };
  for (const auto& n : names) {
    if (n == "paper") {
      paper = true;
      for (const auto s : all_suites) add(s);
    } else {
      add(suite_from_string(n));
    }
  }
  config.suites = std::move(out);
  config.skip_unsupported = paper;
}

namespace {

using clock_type = std::chrono::steady_clock;

double seconds_since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}

// One trained network with its predictions on the test set (its calibrated covariance), on the
// training rows it held back (its raw covariance: trained_model::held_back) and, for NN fusion
// without held-back rows, on the training set.
struct trained_net {
  std::unique_ptr<trained_model> model;
  std::string label;
  io::prediction_file test, held, train;
  bool has_train = false;
  double train_s = 0.0, infer_s = 0.0;
};

// p with its variances as a calibration of scale `scale` states them (p's own divided out).
io::prediction_file with_variance_scale(io::prediction_file p, double scale) {
  for (double& v : p.variance) v *= scale / p.variance_scale;
  p.variance_scale = scale;
  return p;
}

// The positions [N, D] of dataset rows `rows` [N] in `positions` [rows, D] (the dataset's).
std::vector<double> truth_of(std::span<const std::int64_t> rows, const std::vector<double>& positions, std::size_t d) {
  std::vector<double> out(rows.size() * d);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    std::copy_n(positions.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(rows[i]) * d), d,
                out.begin() + static_cast<std::ptrdiff_t>(i * d));
  }
  return out;
}

// The positions [N, D] of p's source rows.
std::vector<double> truth_of(const io::prediction_file& p, const std::vector<double>& positions, std::size_t d) {
  return truth_of(p.source_rows, positions, d);
}

// The calibration of p's stated variances fitted on its rows (held back from training).
eval::variance_calibration fit_calibration(const io::prediction_file& p, const std::vector<double>& positions) {
  if (p.variance.empty() || p.num_rows == 0) return {};
  const auto d = static_cast<std::size_t>(p.num_dims);
  return eval::fit_variance_calibration(p.positions_est, truth_of(p, positions, d), p.variance, p.num_dims);
}

// The fused estimates of one rule, each network's calibrated covariance in and the rule's own
// calibration applied (`test`, `held`), and with every covariance raw (`test_raw`): what the
// tracked row tracks.
struct fused_moments {
  io::prediction_file test, test_raw, held;
  eval::variance_calibration calibration;
};

// The moments of p, without its maps.
io::prediction_file moments_of(const io::prediction_file& p) {
  io::prediction_file m;
  m.num_rows = p.num_rows;
  m.num_dims = p.num_dims;
  m.positions_est = p.positions_est;
  m.variance = p.variance;
  m.variance_scale = p.variance_scale;
  m.source_rows = p.source_rows;
  return m;
}

// The row measuring one network of `suite`: one receiver's, or (kind stacked_network) the one
// on every receiver of the suite stacked - all TX antennas of the AP in multi-antenna, every AP
// in the multi-point suites.
method single_method(suite in_suite, const model_spec& s, method::kind what = method::kind::single_network) {
  method m;
  m.suite = in_suite;
  m.what = s.input.stacked() ? method::kind::stacked_network : what;
  m.inputs = {s.input};
  m.output = s.network.output;
  return m;
}

// A network's name in progress lines and map figures: its row's name in a multi-* suite.
std::string net_label(const model_spec& s) { return label(single_method(suite::multi_antenna, s), 2); }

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

  void run_suite(suite in_suite) {
    if (in_suite == suite::compare) return run_compare();
    if (in_suite == suite::grid_sweep) return run_grid_sweep();
    const auto& h = train_.header();
    const int num_aps = static_cast<int>(h.aps.size()), num_tx = h.aps[0].num_tx;
    std::vector<model_spec> parts;
    model_spec stacked = spec(features::feature_type::autocorr, 0, std::nullopt, nn::output_kind::probmap);
    if (in_suite == suite::multi_antenna) {
      if (num_tx < 2) raise("suite multi-antenna needs >= 2 TX antennas; '{}' has {}", train_.path().string(), num_tx);
      for (int m = 0; m < num_tx; ++m) parts.push_back(spec(features::feature_type::autocorr, 0, m, nn::output_kind::probmap));
    } else if (in_suite == suite::multi_point) {
      if (num_aps < 2) raise("suite multi-point needs >= 2 APs; '{}' has {}", train_.path().string(), num_aps);
      for (std::size_t b = 0; b < h.aps.size(); ++b) parts.push_back(spec(features::feature_type::autocorr, b, 0, nn::output_kind::probmap));
      stacked.input.ap.reset();
      stacked.input.tx = 0;
    } else {
      if (num_aps < 2 || num_tx < 2) {
        raise("suite multi-point-multi-antenna needs >= 2 APs with >= 2 TX antennas; '{}' has {} x {}",
              train_.path().string(), num_aps, num_tx);
      }
      for (std::size_t b = 0; b < h.aps.size(); ++b) {
        for (int m = 0; m < num_tx; ++m) parts.push_back(spec(features::feature_type::autocorr, b, m, nn::output_kind::probmap));
      }
      stacked.input.ap.reset();
    }
    const std::size_t first = report_.methods.size();
    for (const auto& p : parts) add_single(in_suite, p);
    add_single(in_suite, stacked, method::kind::stacked_network);
    for (const auto m : fusion::paper_methods) add_fused(in_suite, parts, m);
    add_beyond_paper(in_suite, parts);
    add_example(in_suite, parts);
    if (config_.invariant_extra) add_invariant_extra(in_suite, first, parts, stacked);
    add_tracked(first);
  }

 private:
  // The suite's best method (lowest mean) recomputed with the offset-invariant features.
  void add_invariant_extra(suite in_suite, std::size_t first, const std::vector<model_spec>& parts, const model_spec& stacked) {
    std::size_t best = first;
    for (std::size_t i = first; i < report_.methods.size(); ++i) {
      if (report_.methods[i].extra) continue;
      if (report_.methods[i].summary.mean_m < report_.methods[best].summary.mean_m) best = i;
    }
    const method best_method = report_.methods[best].method;
    const auto invariant = [this](model_spec s) {
      s.input.features.type = features::feature_type::autocorr_freq;
      s.input.features.compact = config_.base.input.features.compact;
      return s;
    };
    switch (best_method.what) {
      case method::kind::fused: {
        std::vector<model_spec> inv;
        for (const auto& p : parts) inv.push_back(invariant(p));
        // Every fusion rule on the invariant networks: once trained, fusing them costs little.
        for (const auto m : fusion::paper_methods) add_fused(in_suite, inv, m);
        add_beyond_paper(in_suite, inv);
        break;
      }
      case method::kind::stacked_network:
        add_single(in_suite, invariant(stacked), method::kind::stacked_network);
        break;
      case method::kind::single_network:
        for (const auto& p : parts) {
          const auto& best_in = best_method.inputs.front();
          if (p.input.ap == best_in.ap && p.input.tx == best_in.tx) add_single(in_suite, invariant(p));
        }
        break;
    }
  }

  // p's estimates tracked forward in time (`times` [rows] of its dataset), each update trusting
  // p's stated variance, floored as the service floors it (a map on one point has variance 0,
  // which would pin the track to it). The filter's covariance is the tracked variance.
  io::prediction_file track(const io::prediction_file& p, const std::vector<double>& times) const {
    auto tracked = p;
    tracked.variance.resize(p.positions_est.size());
    std::vector<std::size_t> order(p.num_rows);
    std::iota(order.begin(), order.end(), std::size_t{0});
    const auto time_of = [&](std::size_t i) { return times[static_cast<std::size_t>(p.source_rows[i])]; };
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return time_of(a) < time_of(b); });
    fusion::position_tracker tracker(config_.tracker, static_cast<int>(d_));
    std::vector<double> r(d_ * d_), cov(d_ * d_);
    for (const std::size_t i : order) {
      std::fill(r.begin(), r.end(), 0.0);
      for (std::size_t a = 0; a < d_; ++a) r[a * d_ + a] = std::max(p.variance.empty() ? 0.0 : p.variance[i * d_ + a], fusion::default_variance_floor_m2);
      const std::span<double> x(tracked.positions_est.data() + i * d_, d_);
      tracker.update(time_of(i), x, r, x, cov);
      for (std::size_t a = 0; a < d_; ++a) tracked.variance[i * d_ + a] = cov[a * d_ + a];
    }
    return tracked;
  }

  // Beyond the paper: the suite's best fusion (lowest mean) tracked over time, on test data with
  // times (the simulator's paths; captures with pcap times). The filter runs forward only, as
  // the live service does: each estimate uses the packets up to its own. Its calibration is
  // fitted on the held-back training rows tracked alike (each stretch of them a track of its own:
  // the gaps between them exceed max_gap_s).
  void add_tracked(std::size_t first) {
    if (!test_.header().has_time) return;
    std::optional<std::size_t> best;
    for (std::size_t i = first; i < report_.methods.size(); ++i) {
      if (report_.methods[i].method.what != method::kind::fused || !fused_.contains(i)) continue;
      if (!best || report_.methods[i].summary.mean_m < report_.methods[*best].summary.mean_m) best = i;
    }
    if (!best) return;
    const auto& f = fused_.at(*best);
    const auto times = test_.read_times();
    const auto t0 = clock_type::now();
    auto tracked = track(f.test, times);
    const double track_s = seconds_since(t0);
    eval::variance_calibration calibration;
    if (f.held.num_rows > 0 && train_.header().has_time) {
      calibration = fit_calibration(track(f.held, train_.read_times()), train_truth_);
      eval::calibrate(calibration, tracked.variance);
    }
    const auto tracked_raw = track(f.test_raw, times);
    auto id = report_.methods[*best].method;
    id.tracked = true;
    auto row = measure(id, tracked);
    set_calibration(row, calibration, tracked);
    row.raw_coverage = coverage_of(tracked_raw);
    add_raw_inputs(row, tracked_raw);
    row.train_s = report_.methods[*best].train_s;
    row.infer_us_per_sample = report_.methods[*best].infer_us_per_sample + 1e6 * track_s / static_cast<double>(std::max<std::size_t>(1, f.test.num_rows));
    row.transfer_reals = report_.methods[*best].transfer_reals;
    keep(std::move(row));
  }

  // The model of the training dataset's AP `ap` (its index there; nullopt: every AP stacked).
  model_spec spec(features::feature_type type, std::optional<std::size_t> ap, std::optional<int> tx, nn::output_kind output) const {
    model_spec s = config_.base;
    s.input.features.type = type;
    // The compact half exists for the autocorrelations only (beamspace has no redundancy).
    s.input.features.compact = config_.base.input.features.compact && type != features::feature_type::beamspace;
    s.input.ap = ap ? std::optional(io::ap_name(train_.header(), *ap)) : std::nullopt;
    s.input.tx = tx;
    s.network.output = output;
    return s;
  }

  // Two specs train the same network when they read the same receivers and features and
  // predict the same thing on the same grid (the recipe is the experiment's, shared).
  static bool same_network(const model_spec& a, const model_spec& b) {
    return a.input == b.input && a.network.output == b.network.output && a.grid.counts == b.grid.counts &&
           a.grid.file == b.grid.file;
  }

  trained_net& net(const model_spec& s, bool need_train_predictions) {
    auto it = std::find_if(nets_.begin(), nets_.end(), [&](const trained_net& n) { return same_network(n.model->spec, s); });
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
      n.held = std::move(n.model->held_back);
      report_.num_held_back = std::max(report_.num_held_back, n.held.num_rows);
      const auto& rep = n.model->report;
      say(rep.num_validation == 0
              ? fmt::format("  trained in {:.1f} s (last epoch {}{})", n.train_s, rep.best_epoch,
                            n.model->calibration.fitted()
                                ? fmt::format(", covariance x {:.3g} on {} held-back rows", n.model->calibration.variance_scale,
                                              n.model->calibration.num_rows)
                                : std::string())
              : fmt::format("  trained in {:.1f} s (best epoch {}, validation {:.2f} cm)", n.train_s, rep.best_epoch,
                            100 * rep.best_validation_mean_m));
      nets_.push_back(std::move(n));
      it = nets_.end() - 1;
    }
    if (need_train_predictions && !it->has_train) {
      it->train = model::predict(*it->model, train_, config_.threads);
      it->has_train = true;
    }
    return *it;
  }

  // The coverage of p's variances on the test rows.
  std::optional<eval::coverage_summary> coverage_of(const io::prediction_file& p) const {
    if (p.variance.empty()) return std::nullopt;
    return eval::summarise_coverage(p.positions_est, truth_of(p, truth_, d_), p.variance, static_cast<int>(d_));
  }

  // For a row whose positions weigh the covariances: the errors with raw covariances in, beside
  // the row's own (paired over the test rows both have).
  void add_raw_inputs(method_result& r, const io::prediction_file& raw) const {
    const auto errors = eval::distance_errors(raw.positions_est, truth_of(raw, truth_, d_), static_cast<int>(d_));
    r.raw_input_summary = eval::summarise(errors);
    if (errors.size() != r.errors.size() || errors.size() < 2) return;
    double mean = 0.0, sq = 0.0;
    for (std::size_t i = 0; i < errors.size(); ++i) mean += r.errors[i] - errors[i];
    mean /= static_cast<double>(errors.size());
    for (std::size_t i = 0; i < errors.size(); ++i) sq += std::pow(r.errors[i] - errors[i] - mean, 2);
    r.raw_input_difference_se_m = std::sqrt(sq / static_cast<double>(errors.size() - 1) / static_cast<double>(errors.size()));
  }

  // The row's calibration; its coverage becomes the calibrated ellipses' (each level scaled as
  // the held-back rows said), the calibrated covariance's Gaussian ones kept beside it.
  void set_calibration(method_result& r, const eval::variance_calibration& c, const io::prediction_file& p) const {
    r.calibration = c;
    if (!r.coverage) return;
    r.gaussian_coverage = r.coverage;
    r.coverage = eval::summarise_coverage(r.mahalanobis2, p.variance, static_cast<int>(d_), c.ellipse_scales());
  }

  method_result measure(const method& id, const io::prediction_file& p) {
    method_result r;
    r.method = id;
    r.name = label(id, static_cast<int>(d_));
    r.features = features::to_string(id.inputs.front().features.type);
    r.extra = beyond_paper(id);
    r.rows = p.source_rows;
    r.estimates = p.positions_est;
    const auto truth = truth_of(p, truth_, d_);
    r.errors = eval::distance_errors(p.positions_est, truth, static_cast<int>(d_));
    r.summary = eval::summarise(r.errors);
    if (!p.variance.empty()) {
      r.mahalanobis2 = eval::mahalanobis_squared(p.positions_est, truth, p.variance, static_cast<int>(d_));
      r.coverage = eval::summarise_coverage(r.mahalanobis2, p.variance, static_cast<int>(d_));
    }
    return r;
  }

  // Prints the row's errors and adds it to the report.
  void keep(method_result r) {
    say(fmt::format("  {:<44} mean {:6.2f} cm  median {:6.2f} cm  p95 {:6.2f} cm", r.name, 100 * r.summary.mean_m,
                    100 * r.summary.median_m, 100 * r.summary.p95_m));
    report_.methods.push_back(std::move(r));
  }

  void add_single(suite in_suite, const model_spec& s, method::kind what = method::kind::single_network,
                  int grid_count = 0) {
    auto& n = net(s, false);
    auto id = single_method(in_suite, s, what);
    id.grid_count = grid_count;
    auto r = measure(id, n.test);
    set_calibration(r, n.model->calibration, n.test);
    r.raw_coverage = coverage_of(with_variance_scale(moments_of(n.test), 1.0));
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
  void add_beyond_paper(suite in_suite, const std::vector<model_spec>& parts) {
    std::vector<double> temperatures{2.0};
    if (parts.size() > 2) temperatures.push_back(static_cast<double>(parts.size()));  // geometric mean
    for (const double t : temperatures) add_fused(in_suite, parts, fusion::method::probability_conflation, t);
    add_fused(in_suite, parts, fusion::method::probability_conflation, 1.0, 4);
    add_fused(in_suite, parts, fusion::method::gaussian_conflation_full);
  }

  void add_fused(suite in_suite, const std::vector<model_spec>& parts, fusion::method m, double temperature = 1.0,
                 int refine = 1) {
    const bool nn_fusion = m == fusion::method::nn_fusion;
    // Every network held rows of the training file back (their usable ones: a row one AP did not
    // hear is another network's too few, so the rule fuses the rows all have): on
    // those, the rule's own calibration is fitted and NN fusion's layer learns. With none, or too
    // few in common, the layer learns on the networks' training maps, as before calibration.
    std::vector<std::int64_t> common;  // the held-back rows every network has (source rows ascend)
    for (std::size_t b = 0; b < parts.size(); ++b) {
      const auto& rows = net(parts[b], false).held.source_rows;
      if (b == 0) {
        common = rows;
        continue;
      }
      std::vector<std::int64_t> both;
      std::set_intersection(common.begin(), common.end(), rows.begin(), rows.end(), std::back_inserter(both));
      common = std::move(both);
    }
    const bool all_held = common.size() >= eval::min_calibration_rows;
    std::vector<io::prediction_file> inputs, inputs_raw, held, fit;
    double train_s = 0.0, infer_s = 0.0;
    // Refinement runs at the central processor on the maps the APs sent: it adds to the fusion's
    // time, not to the reals sent (K per map, the networks' own grid).
    std::size_t sent_k = 0;
    std::vector<std::int64_t> stretches;  // the first network's held-back ranges (calibration_rows)
    for (const auto& p : parts) {
      auto& n = net(p, nn_fusion && !all_held);
      if (stretches.empty()) stretches = n.model->calibration_rows;
      sent_k = n.test.num_grid_points;
      const auto t_refine = clock_type::now();
      inputs.push_back(pipeline::refine_predictions(n.test, refine, n.label));
      infer_s += seconds_since(t_refine);
      inputs_raw.push_back(with_variance_scale(inputs.back(), 1.0));
      if (all_held) {
        held.push_back(pipeline::refine_predictions(with_variance_scale(n.held, n.model->calibration.variance_scale), refine, n.label));
      } else if (nn_fusion) {
        fit.push_back(pipeline::refine_predictions(n.train, refine, n.label));
      }
      train_s += n.train_s;
      infer_s += n.infer_s;
    }
    std::optional<fusion::linear_fusion> weights;
    std::vector<double> nn_covariance;  // the layer's error on its held-out fit rows, as csipos fuse states it
    eval::variance_calibration nn_calibration;
    auto t0 = clock_type::now();
    if (nn_fusion) {
      const auto& on = all_held ? held : fit;
      const auto rows = pipeline::align_rows(on);
      auto positions = truth_of(rows.source_rows, train_truth_, d_);
      auto stacked = pipeline::stacked_maps(on, rows);
      weights = fusion::linear_fusion::averaging(inputs[0].grid_points, inputs[0].num_dims, inputs.size());
      // Every fifth stretch of the held-back rows calibrates a layer learned on the others: rows of
      // one stretch are neighbours, so a random share of them (the layer's own hold-out) would be
      // near copies of what it learned. The layer that fuses is then learned on all of them and
      // states the first one's calibrated covariance: at least as accurate, so if anything its
      // ellipses err wide.
      const std::size_t n = rows.source_rows.size(), cols = n > 0 ? stacked.size() / n : 0;
      std::vector<std::size_t> calibrating;
      if (all_held) {
        for (std::size_t i = 0; i < n; ++i) {
          if (model::range_of(stretches, rows.source_rows[i]) % 5 == 4) calibrating.push_back(i);
        }
      }
      if (calibrating.size() >= eval::min_calibration_rows && calibrating.size() < n) {
        std::vector<float> learn_maps, check_maps;
        std::vector<double> learn_positions, check_positions;
        for (std::size_t i = 0, c = 0; i < n; ++i) {
          const bool check = c < calibrating.size() && calibrating[c] == i;
          c += check;
          auto& maps = check ? check_maps : learn_maps;
          auto& truth = check ? check_positions : learn_positions;
          maps.insert(maps.end(), stacked.begin() + static_cast<std::ptrdiff_t>(i * cols), stacked.begin() + static_cast<std::ptrdiff_t>((i + 1) * cols));
          truth.insert(truth.end(), positions.begin() + static_cast<std::ptrdiff_t>(i * d_), positions.begin() + static_cast<std::ptrdiff_t>((i + 1) * d_));
        }
        nn_covariance = weights->train(learn_maps, learn_positions, n - calibrating.size(), {}).residual_covariance;
        std::vector<double> estimates(calibrating.size() * d_), variances(calibrating.size() * d_);
        for (std::size_t i = 0; i < calibrating.size(); ++i) {
          weights->apply(std::span<const float>(check_maps).subspan(i * cols, cols), std::span<double>(estimates).subspan(i * d_, d_));
          for (std::size_t a = 0; a < d_; ++a) variances[i * d_ + a] = nn_covariance[a * d_ + a];
        }
        nn_calibration = eval::fit_variance_calibration(estimates, check_positions, variances, static_cast<int>(d_));
        weights = fusion::linear_fusion::averaging(inputs[0].grid_points, inputs[0].num_dims, inputs.size());
        weights->train(stacked, positions, n, {});
      } else {
        nn_covariance = weights->train(stacked, positions, n, {}).residual_covariance;
      }
      train_s += seconds_since(t0);
    }
    t0 = clock_type::now();
    fusion::fuse_context context;
    context.conflation.temperature = temperature;
    context.nn = weights ? &*weights : nullptr;
    context.nn_covariance = nn_covariance;
    const auto fused = pipeline::fuse_predictions(inputs, m, context);
    infer_s += seconds_since(t0);
    fused_moments fm;
    fm.test = moments_of(fused.predictions);
    fm.test_raw = moments_of(pipeline::fuse_predictions(inputs_raw, m, context).predictions);
    // NN fusion's covariance is its layer's error on rows it did not learn from already; the
    // held-back rows taught the layer, so they cannot calibrate it too.
    if (all_held && !nn_fusion) {
      fm.held = moments_of(pipeline::fuse_predictions(held, m, context).predictions);
      fm.calibration = fit_calibration(fm.held, train_truth_);
      eval::calibrate(fm.calibration, fm.test.variance);
      eval::calibrate(fm.calibration, fm.held.variance);
    } else if (nn_calibration.fitted()) {
      fm.calibration = nn_calibration;
      eval::calibrate(fm.calibration, fm.test.variance);
    }
    method id;
    id.suite = in_suite;
    id.what = method::kind::fused;
    for (const auto& p : parts) id.inputs.push_back(p.input);
    id.rule = m;
    id.temperature = temperature;
    id.refine = refine;
    auto r = measure(id, fm.test);
    set_calibration(r, fm.calibration, fm.test);
    r.raw_coverage = coverage_of(fm.test_raw);
    if (fusion::weighs_by_covariance(m)) add_raw_inputs(r, fm.test_raw);
    fused_[report_.methods.size()] = std::move(fm);  // for the tracked row (add_tracked)
    r.train_s = train_s;
    r.infer_us_per_sample = 1e6 * infer_s / static_cast<double>(std::max<std::size_t>(1, r.rows.size()));
    r.transfer_reals = fusion::transfer_reals(m, sent_k, inputs.size(), inputs[0].num_dims);
    keep(std::move(r));
  }

  // The test sample in the middle of the test path: each network's map and their conflation.
  void add_example(suite in_suite, const std::vector<model_spec>& parts) {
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
    e.suite = in_suite;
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
    std::vector<feature_type> types{feature_type::beamspace, feature_type::autocorr};
    if (config_.invariant_extra) types.push_back(feature_type::autocorr_freq);
    for (const auto type : types) {
      for (const auto output : {nn::output_kind::coords, nn::output_kind::probmap}) {
        add_single(suite::compare, spec(type, 0, std::nullopt, output));
      }
    }
  }

  void run_grid_sweep() {
    for (const int k : config_.sweep_counts) {
      auto s = spec(features::feature_type::autocorr, 0, std::nullopt, nn::output_kind::probmap);
      s.grid.counts.assign(d_, k);
      s.grid.file.clear();
      add_single(suite::grid_sweep, s, method::kind::single_network, k);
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
  std::deque<trained_net> nets_;  // a deque: references to its elements stay valid as it grows
  std::map<std::size_t, fused_moments> fused_;  // report_.methods index -> its fused moments
  experiment_report report_;
};

}  // namespace

experiment_report run_experiment(const io::dataset_reader& train, const io::dataset_reader& test,
                                 const experiment_config& config,
                                 const std::function<void(const std::string&)>& progress) {
  const auto t0 = clock_type::now();
  validate(config);
  const auto& h = train.header();
  if (test.header().num_dims != h.num_dims || test.header().aps.size() != h.aps.size()) {
    raise("'{}' and '{}' do not match: {} and {} APs, {}-D and {}-D positions", train.path().string(),
          test.path().string(), h.aps.size(), test.header().aps.size(), h.num_dims, test.header().num_dims);
  }
  // Before any training (as predict would refuse each network's test file afterwards): one room,
  // one OFDM grid, the same antennas.
  const auto& th = test.header();
  if (io::other_scenario(h.scenario, th.scenario)) {
    raise("'{}' is scenario '{}', '{}' is '{}': another room, whose positions are in another frame", train.path().string(),
          h.scenario, test.path().string(), th.scenario);
  }
  if (io::other_area(h.area_min_m, h.area_max_m, th.area_min_m, th.area_max_m)) {
    raise("'{}' has the target area [{}] to [{}] m, '{}' [{}] to [{}] m: another room or another frame", train.path().string(),
          fmt::join(h.area_min_m, ", "), fmt::join(h.area_max_m, ", "), test.path().string(), fmt::join(th.area_min_m, ", "),
          fmt::join(th.area_max_m, ", "));
  }
  const auto& n = h.numerology;
  const auto& tn = th.numerology;
  if (n.num_subcarriers != tn.num_subcarriers || n.used_subcarriers != tn.used_subcarriers ||
      n.subcarrier_spacing_hz != tn.subcarrier_spacing_hz) {
    raise("'{}' has W = {} ({} trained tones, {:g} kHz apart), '{}' W = {} ({}, {:g} kHz): another OFDM grid", train.path().string(),
          n.num_subcarriers, n.used_subcarriers.size(), n.subcarrier_spacing_hz / 1e3, test.path().string(), tn.num_subcarriers,
          tn.used_subcarriers.size(), tn.subcarrier_spacing_hz / 1e3);
  }
  for (std::size_t b = 0; b < h.aps.size(); ++b) {
    if (h.aps[b].num_rx != th.aps[b].num_rx || h.aps[b].num_tx != th.aps[b].num_tx) {
      raise("AP {} has {} x {} antennas in '{}', {} x {} in '{}'", b + 1, h.aps[b].num_rx, h.aps[b].num_tx, train.path().string(),
            th.aps[b].num_rx, th.aps[b].num_tx, test.path().string());
    }
  }
  runner r(train, test, config, progress);
  auto& rep = r.report();
  rep.scenario = h.scenario.empty() ? train.path().stem().string() : h.scenario;
  rep.train_file = train.path().string();
  rep.test_file = test.path().string();
  rep.train_fingerprint = io::dataset_fingerprint(train);
  rep.test_fingerprint = io::dataset_fingerprint(test);
  rep.num_train = train.num_samples();
  rep.num_test = test.num_samples();
  if (h.has_time && train.num_samples() > 0) {
    const auto times = train.read_times();
    const auto [first, last] = std::minmax_element(times.begin(), times.end());
    rep.train_survey_s = *last - *first;
  }
  rep.network = config.base.network;
  rep.training = config.base.training;
  rep.precision = nn::resolve(config.base.training.precision);
  rep.grid = config.base.grid.counts;
  rep.num_dims = h.num_dims;
  rep.test_positions = test.read_positions();
  rep.suites = config.suites;
  if (config.skip_unsupported) {
    const bool multi_tx = h.aps[0].num_tx >= 2, multi_ap = h.aps.size() >= 2;
    std::erase_if(rep.suites, [&](suite s) {
      return (s == suite::multi_antenna && !multi_tx) || (s == suite::multi_point && !multi_ap) ||
             (s == suite::multi_point_multi_antenna && !(multi_tx && multi_ap));
    });
  }
  for (std::size_t i = 0; i < rep.suites.size(); ++i) {
    if (progress) progress(fmt::format("suite {} ({} of {})", to_string(rep.suites[i]), i + 1, rep.suites.size()));
    r.run_suite(rep.suites[i]);
  }
  rep.elapsed_s = seconds_since(t0);
  return rep;
}

}  // namespace csipos::experiment
