// SPDX-License-Identifier: MIT
// The experiment report: DIR/results.json (the contract in docs/experiments.md plus per-suite detail),
// DIR/results.md (the paper's tables) and DIR/plots/*.png drawn by gnuplot (pngcairo) from the
// data files it leaves in DIR/plots/data/ (docs/experiments.md lists every plot). Every file
// is written to a temporary name and renamed, so an interrupted run leaves no half file.
#pragma once

#include "csipos/experiment/experiment.h"

#include <filesystem>
#include <string>
#include <vector>

namespace csipos::experiment {

/// results.json as text (ordered keys: scenario, n_train, n_test, grid, methods, ...).
std::string results_json(const experiment_report& report);
/// results.md as text.
std::string results_markdown(const experiment_report& report, const std::vector<std::string>& plots);

struct plot_options {
  /// Error CDFs on a log axis over the whole range, instead of a linear one up to 1.15 x the
  /// largest 95th percentile (DIR/plots/plots.gp has the same switch, `cdf_log`).
  bool cdf_log_x = false;
};

/// Draws every plot into dir/plots, with dir/plots/plots.gp, which redraws them from any
/// directory; returns the PNG paths relative to `dir`. When gnuplot is not installed, returns
/// nothing and sets `why_not`.
std::vector<std::string> write_plots(const experiment_report& report, const std::filesystem::path& dir,
                                     std::string& why_not, const plot_options& options = {});

}  // namespace csipos::experiment
