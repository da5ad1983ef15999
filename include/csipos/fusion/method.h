// SPDX-License-Identifier: MIT
// The fusion rules of section IV, as values: their names, and what each one reads. Every caller
// that must know whether a rule needs the maps, their grid, covariances or trained weights asks
// reads() here; fusion/fuse.h is the one place the rules are told apart to be run.
#pragma once

#include <array>
#include <string>

namespace csipos::fusion {

enum class method {
  averaging,
  probability_conflation,
  gaussian_conflation,
  nn_fusion,
  /// Beyond the paper: Gaussian conflation with each map's full covariance matrix.
  gaussian_conflation_full,
};

/// The paper's four rules, in the order of its tables (Fig. 11): what an experiment runs first.
inline constexpr std::array<method, 4> paper_methods = {method::averaging, method::probability_conflation,
                                                        method::gaussian_conflation, method::nn_fusion};

/// "avg", "prob", "gauss", "nn", "gauss-full" (the CLI's names).
std::string to_string(method m);
/// The inverse of to_string; throws csipos::error naming the names there are.
method method_from_string(const std::string& name);
inline void parse(const std::string& name, method& out) { out = method_from_string(name); }
/// The paper's label: "averaging", "prob. conflation", "Gaussian conflation", "NN fusion"; and
/// "Gaussian conflation (full cov.)" for the one beyond it.
std::string paper_label(method m);

/// What a rule reads of each estimate besides its mean, and what it needs besides the estimates.
struct rule_inputs {
  /// Per-axis variances: Gaussian conflation's weights; averaging's reported spread.
  bool variances = false;
  /// Full D x D covariances (gauss-full): an estimate's own (a live report carries it), or
  /// computed from its map over `grid` when the estimate has none.
  bool covariances = false;
  /// The maps themselves (prob, nn): K reals per estimate travel, not moments.
  bool maps = false;
  /// The maps' grid (prob; gauss-full when it computes the covariances from the maps).
  bool grid = false;
  /// A trained layer (nn), which comes with its own grid and slot order.
  bool weights = false;
};
rule_inputs reads(method m);
/// Whether the rule reads the maps' values when given a file or arrays of moments and maps: prob
/// and nn, and gauss-full, whose covariances come from the maps (files keep only the diagonal).
/// Averaging and gauss need only the moments.
bool reads_maps(method m);
/// Whether each estimate weighs the fix as evidence of its own (the conflations: gauss, prob,
/// gauss-full), so that one receiver's estimate given twice counts twice. Averaging and NN
/// fusion's trained weights count nothing twice.
bool weighs_evidence(method m);
/// Whether the fused position itself depends on the estimates' covariances (gauss, gauss-full
/// weigh each mean by its inverse covariance): calibrating the covariances moves these fixes,
/// the other rules' positions stay.
bool weighs_by_covariance(method m);
/// Whether the rule's result is itself a map over the grid (probability conflation): fuse()
/// writes it to its fused_map, and a prediction file keeps it.
bool gives_map(method m);

}  // namespace csipos::fusion
