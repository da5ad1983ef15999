// SPDX-License-Identifier: MIT
// What a row of the experiment's tables measures, as a value: its suite, whether it is one
// network, the stacked network or a fusion of several, the networks' receivers and features,
// the fusion rule and its beyond-the-paper variants. The row's name in the tables, the JSON and
// the plots is rendered from it in one place, label(); nothing parses a name back.
#pragma once

#include "csipos/features/feature_config.h"
#include "csipos/fusion/transfer.h"
#include "csipos/nn/model.h"
#include "csipos/pipeline/feature_stream.h"

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace csipos::experiment {

/// The suites of section V (docs/experiments.md).
enum class suite { multi_antenna, multi_point, multi_point_multi_antenna, compare, grid_sweep };

/// Every suite, in the order `--suite paper` runs them.
inline constexpr std::array all_suites{suite::multi_antenna, suite::multi_point, suite::multi_point_multi_antenna,
                                       suite::compare, suite::grid_sweep};

/// "multi-antenna", "multi-point", "multi-point-multi-antenna", "compare", "grid-sweep".
std::string to_string(suite s);
/// Parses a suite name; throws csipos::error naming it and listing the names.
suite suite_from_string(const std::string& name);
inline void parse(const std::string& name, suite& out) { out = suite_from_string(name); }

struct method {
  enum class kind {
    /// One network on one AP (one TX antenna or all).
    single_network,
    /// One network on every (AP, TX) feature vector stacked ("1 NN, stacked features").
    stacked_network,
    /// Several networks' maps fused by `rule`.
    fused,
  };
  experiment::suite suite = experiment::suite::compare;
  kind what = kind::single_network;
  /// The networks' receivers and features: one for a single or stacked network, one per fused map.
  std::vector<pipeline::feature_selection> inputs;
  nn::output_kind output = nn::output_kind::probmap;
  /// The fusion rule (fused only).
  std::optional<fusion::method> rule{};
  /// Beyond the paper: conflation of tempered maps p^(1/T), of maps refined onto a finer grid.
  double temperature = 1.0;
  int refine = 1;
  /// The grid-sweep suite's K (K x K grid); 0 elsewhere.
  int grid_count = 0;
  /// Beyond the paper: the fused positions tracked over time (live/position_tracker.h, the
  /// constant-velocity Kalman filter the live fusion service runs), in the test rows' time order.
  bool tracked = false;
};

/// Whether the features are the offset-invariant ones (autocorr-freq) rather than the paper's.
bool offset_invariant(const method& m);
/// Beyond the paper: offset-invariant features, a tempered or refined conflation, the
/// full-covariance Gaussian conflation, or tracking. Marked * in the tables.
bool beyond_paper(const method& m);
/// The row's name, e.g. "1 NN, AP1 TX2", "4 NN, prob. conflation, maps refined x4",
/// "our features, coordinates", "K = 22 (484 points)", "... [offset-invariant features]".
std::string label(const method& m, int num_dims);
/// One network's name in the paper's form: "1 NN, AP1 TX2" (the AP by its name, the TX antenna
/// counted from 1), "1 NN, AP1" (every TX antenna), "1 NN, stacked features".
std::string network_label(const pipeline::feature_selection& input);

}  // namespace csipos::experiment
