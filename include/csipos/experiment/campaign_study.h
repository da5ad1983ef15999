// SPDX-License-Identifier: MIT
// What the repository measured about campaign length, for the report to say beside the paper's
// rows what a longer survey reaches: one study of the simulated two-AP room on the main job's
// recipe (bench/error_per_second.py --only mp-campaign; docs/accuracy.md, "Campaign length").
// These are that study's figures, not the run's the report describes; the report says so.
#pragma once

#include "csipos/nn/model.h"

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace csipos::experiment {

struct campaign_point {
  /// Training rows of each network (a prefix of one long walk).
  std::size_t rows = 0;
  /// The four networks' training seconds on the paper's features (csipos train, process start
  /// to exit, each; the offset-invariant ones train about 10 % faster).
  double train_s = 0.0;
  /// Mean errors [cm], 4 NN fused by Gaussian conflation: on the paper's features (the paper's
  /// method) and on the offset-invariant features (not measured on the longest campaigns).
  double paper_method_cm = 0.0;
  std::optional<double> invariant_cm;
};

struct campaign_study {
  /// The scenario it was measured on, and the recipe: what a run must share to compare.
  std::string scenario;
  std::vector<int> hidden;
  int epochs = 0, batch_size = 0;
  double learning_rate = 0.0;
  nn::training_precision precision = nn::training_precision::f32;
  /// Survey packets per second: rows to hours.
  double packet_rate_hz = 0.0;
  /// Where it is written up.
  std::string where;
  std::vector<campaign_point> points;  // by rows, ascending
};

/// The study measured on `scenario`, if any.
std::optional<campaign_study> campaign_study_of(const std::string& scenario);

/// Rows at which the paper's method's mean error, falling as a power of the rows through the
/// study's last two points, reaches `target_cm` (an extrapolation, said as one); nullopt when the
/// error did not fall between them.
std::optional<double> rows_for(const campaign_study& study, double target_cm);

}  // namespace csipos::experiment
