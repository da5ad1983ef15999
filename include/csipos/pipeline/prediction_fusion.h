// SPDX-License-Identifier: MIT
// Fusing the prediction files of several per-(AP, TX) networks for the same test rows
// (section IV): rows are matched by their source row, so files that dropped different unusable
// rows still fuse on the rows they share.
#pragma once

#include "csipos/fusion/fuse.h"
#include "csipos/grid/grid.h"
#include "csipos/io/prediction_file.h"

#include <span>

namespace csipos::pipeline {

/// Rows of `inputs` aligned on the source rows they all contain (in increasing source row):
/// row_index[b][i] is the row of input b for the i-th shared source row.
struct aligned_rows {
  std::vector<std::int64_t> source_rows;
  std::vector<std::vector<std::size_t>> row_index;
};
aligned_rows align_rows(std::span<const io::prediction_file> inputs);

/// Stacked maps [N_shared, B' K] of the aligned rows; every input must carry maps on one grid.
std::vector<float> stacked_maps(std::span<const io::prediction_file> inputs, const aligned_rows& rows);

/// Checks the inputs can be fused with `method` (>= 1 input, same D; maps on the same grid for
/// prob / nn / gauss); throws csipos::error naming input `names[b]` and the mismatch.
void check_fusable(std::span<const io::prediction_file> inputs, std::span<const std::string> names,
                   fusion::method method);

struct fused_predictions {
  io::prediction_file predictions;
  /// Probability conflation: samples whose maps were disjoint (the floor rule decided).
  std::size_t num_floored = 0;
};

/// The predictions with every map interpolated onto a regular grid `factor` times finer
/// (grid/refine.h) and their means and per-axis variances recomputed from the refined maps:
/// probability conflation then multiplies maps that have room between the training grid's
/// points. factor 1 returns `p` unchanged. Throws csipos::error naming `name` when `p` has no
/// maps or its grid is not a regular lattice.
io::prediction_file refine_predictions(const io::prediction_file& p, int factor, const std::string& name);

/// A test-time ensemble's predictive maps: `members` prediction files of the same network
/// trained with different seeds, aligned on their shared rows, become one file whose map is the
/// members' mean map (the mixture: each member equally likely right) with its mean and per-axis
/// variances recomputed. Seeds of one network share its information, so their maps are
/// averaged; different APs and TX antennas carry independent information, so their (ensemble)
/// maps are then fused by the rule. Throws csipos::error naming `names[i]` when the members are
/// not maps on one grid.
io::prediction_file ensemble_mean(std::span<const io::prediction_file> members, std::span<const std::string> names);

/// Fuses the aligned rows with `rule` (fusion::fuse, row by row). The context's grid and D are
/// the inputs' own; its layer is required for nn_fusion (trained weights on the inputs' grid).
fused_predictions fuse_predictions(std::span<const io::prediction_file> inputs, fusion::method rule,
                                   fusion::fuse_context context = {});

}  // namespace csipos::pipeline
