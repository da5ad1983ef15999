// SPDX-License-Identifier: MIT
// The experiment runner of section V: trains the networks a suite needs (each one once, shared
// between suites), fuses their maps and measures every method of the paper's tables on the test
// set. Suites (docs/experiments.md):
//   multi-antenna              one AP, its TX antennas: 1 NN per TX, stacked, {MT} NN fusions
//   multi-point                one TX antenna, every AP: 1 NN per AP, stacked, {B} NN fusions
//   multi-point-multi-antenna  every (AP, TX): 1 NN each, stacked, {B MT} NN fusions
//   compare                    conventional vs. paper features x coordinates vs. maps (Fig. 8)
//   grid-sweep                 K x K grids, K in {4, 6, 12, 22, 32, 42} (Fig. 7)
//   paper                      all of the above that the data supports
// The paper's suites use its feature definition (autocorr); each also reports its best method
// recomputed with the offset-invariant features (autocorr-freq) as an extra, labelled row.
#pragma once

#include "csipos/eval/coverage.h"
#include "csipos/eval/metrics.h"
#include "csipos/experiment/method.h"
#include "csipos/fusion/position_tracker.h"
#include "csipos/model/model.h"
#include "csipos/io/dataset.h"

#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

namespace csipos::experiment {

/// The suite a dataset is made for (multi-antenna needs MT >= 2; multi-point needs >= 2 APs):
/// for --train/--test files without --suite.
std::vector<suite> suites_for(const io::dataset_header& header);

/// csipos train's recipe with the paper's features (autocorr, compact).
inline model::model_spec paper_base() {
  model::model_spec s;
  s.input.features.type = features::feature_type::autocorr;
  return s;
}

struct experiment_config {
  /// Suites to run, in this order.
  std::vector<suite> suites{all_suites.begin(), all_suites.end()};
  /// Leave out the suites the data cannot support (`--suite paper`) instead of refusing them.
  bool skip_unsupported = true;
  /// Recipe shared by every network: network widths, training, grid, targets, feature options
  /// (AP and TX are set per method; the type is the paper's, autocorr, except in the compare
  /// suite and the offset-invariant extra rows, which name theirs).
  model::model_spec base = paper_base();
  /// The grid-sweep suite's K values.
  std::vector<int> sweep_counts{4, 6, 12, 22, 32, 42};
  /// Add the offset-invariant row to each paper suite.
  bool invariant_extra = true;
  /// The tracker of the "+ tracking" row (test data with times only).
  fusion::tracker_config tracker;
  int threads = 2;

  bool operator==(const experiment_config&) const = default;
};

/// The field list of experiment_config (core/fields.h): the report's config.json and the
/// `csipos experiment` options. The base spec's sections stand at the top level; its feature
/// type, AP, TX antenna and output are set per method, so they are not listed.
template <typename Visitor, typename Config>
  requires std::is_same_v<std::remove_const_t<Config>, experiment_config>
void visit_fields(Visitor& v, Config& c) {
  v.field("suites", c.suites, {});
  v.field("skip_unsupported", c.skip_unsupported, {});
  v.field("sweep_counts", c.sweep_counts,
          {.flag = "--sweep", .help = "grid-sweep suite: K values of the K x K grids", .min = 2, .min_count = 1});
  v.field("invariant_extra", c.invariant_extra,
          {.flag = "--extra,!--no-extra", .help = "add the offset-invariant extra row to each paper suite, or not"});
  v.field("threads", c.threads, {.min = 1});
  v.section("tracker", c.tracker);
  v.section("features", c.base.input.features);
  v.section("network", c.base.network);
  v.section("training", c.base.training);
  v.section("grid", c.base.grid);
  v.section("targets", c.base.targets);
  v.section("augmentation", c.base.augmentation);
}

/// Checks every field's range; throws csipos::error naming the section and field.
void validate(const experiment_config& config);

/// `--suite` names: "paper" (every suite the data supports) and suite names, in order; throws
/// csipos::error naming an unknown one.
void set_suites(experiment_config& config, const std::vector<std::string>& names);

/// One row of a results table.
struct method_result {
  experiment::method method;
  /// label(method): the row's name everywhere it is shown.
  std::string name;
  /// The networks' feature type ("autocorr", "autocorr-freq", "beamspace").
  std::string features;
  eval::error_summary summary;
  /// Reals per sample sent to the central processor.
  std::size_t transfer_reals = 0;
  /// Training time of everything the method needs [s] (shared networks counted in full).
  double train_s = 0.0;
  /// Batched inference time per test sample of everything the method runs [us].
  double infer_us_per_sample = 0.0;
  /// beyond_paper(method): marked * in the tables.
  bool extra = false;
  /// Per test sample (aligned with `rows`): estimates [N, D] and distance errors [N].
  std::vector<std::int64_t> rows;
  std::vector<double> estimates, errors;
  /// How the per-axis variance the method states covers its errors (eval/coverage.h), and each
  /// sample's squared Mahalanobis distance [N] (for the reliability plot); empty for methods
  /// without a variance (coordinate networks).
  std::optional<eval::coverage_summary> coverage;
  std::vector<double> mahalanobis2;
  /// The row's covariance calibration, fitted on the training rows held back from every network
  /// (docs/fusion.md, "Calibrated covariances"): a network's own; for a fusion rule or the tracker,
  /// the fused (tracked) estimates of those rows, each network's calibrated covariance in. Its
  /// scale is in the stated variance `coverage` measures; identity without held-back rows.
  eval::variance_calibration calibration;
  /// The same estimates' coverage with every covariance raw (the maps' own, fused as they are),
  /// and with the calibrated covariance's Gaussian ellipses (`coverage` is the calibrated
  /// ellipses', each level its own scale).
  std::optional<eval::coverage_summary> raw_coverage, gaussian_coverage;
  /// For the rules whose positions weigh the covariances (the Gaussian conflations, the tracker):
  /// the errors with every network's raw covariance in (the row's own are with the calibrated
  /// ones), and the paired standard error [m] of the difference of the two mean errors over the
  /// test rows.
  std::optional<eval::error_summary> raw_input_summary;
  double raw_input_difference_se_m = 0.0;
};

/// One test sample's maps, for the figure "maps per network next to the fused map".
struct example_maps {
  experiment::suite suite = experiment::suite::multi_antenna;
  std::int64_t row = -1;
  std::vector<double> truth;                 // [D]
  std::vector<std::string> names;            // one per map, the fused map last
  std::vector<std::vector<float>> maps;      // [K] each
  std::vector<double> grid_points;           // [K, D]
  std::vector<int> grid_shape;
};

struct experiment_report {
  std::string scenario, train_file, test_file;
  /// io::dataset_fingerprint of the two files: what the numbers were measured on.
  std::string train_fingerprint, test_fingerprint;
  std::size_t num_train = 0, num_test = 0;
  /// Training rows the networks held back to calibrate on (the most any network did; 0: none).
  std::size_t num_held_back = 0;
  /// How long the training campaign took to record [s]: its last time minus its first; NaN
  /// for data without times.
  double train_survey_s = std::numeric_limits<double>::quiet_NaN();
  /// Every network's widths and training recipe, and the precision its products ran in.
  nn::network_config network;
  nn::training_config training;
  nn::training_precision precision = nn::training_precision::f32;
  std::vector<int> grid;
  std::vector<suite> suites;
  std::vector<method_result> methods;
  std::vector<example_maps> examples;
  /// Test positions [N, D] by dataset row, for plots.
  std::vector<double> test_positions;
  int num_dims = 2;
  double elapsed_s = 0.0;
};

/// Runs the suites; `progress` gets one line per step ("training 1 NN, AP1 TX2 (3 of 9)").
experiment_report run_experiment(const io::dataset_reader& train, const io::dataset_reader& test,
                                 const experiment_config& config,
                                 const std::function<void(const std::string&)>& progress = {});

}  // namespace csipos::experiment
