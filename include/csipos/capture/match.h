// SPDX-License-Identifier: MIT
// Multi-campaign matching (paper section V-A): per-AP datasets recorded separately along about
// the same track become one multi-AP dataset by pairing samples whose ground-truth positions are
// within a distance, each sample used at most once.
#pragma once

#include <cstddef>
#include <filesystem>
#include <span>
#include <vector>

namespace csipos::capture {

/// Pairs (i, j) of rows of a [Na, D] and b [Nb, D] with |a_i - b_j| <= max_dist_m, each row in
/// at most one pair, nearest pairs first (greedy on distance, ties by index), found with a
/// uniform-grid spatial index of cell max_dist_m. Pairs come sorted by i.
std::vector<std::pair<std::size_t, std::size_t>> match_positions(std::span<const double> a, std::span<const double> b,
                                                                 int num_dims, double max_dist_m);

struct match_report {
  std::vector<std::size_t> rows_in;  // per input
  std::size_t rows_out = 0;
  double max_distance_m = 0.0, mean_distance_m = 0.0;
};

/// Matches the datasets (same OFDM grid and dimensions; every AP of every input kept, in input
/// order) and writes one dataset atomically. Each output row's position is the mean of its
/// matched positions, its time that of the first input. With more than two inputs, each further
/// input is matched against the first one's positions of the rows matched so far.
/// Throws csipos::error naming the input that does not fit.
match_report match_datasets(const std::vector<std::filesystem::path>& inputs, const std::filesystem::path& out,
                            double max_dist_m);

}  // namespace csipos::capture
