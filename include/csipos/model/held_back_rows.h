// SPDX-License-Identifier: MIT
#pragma once
// Which rows of a survey `train` holds back to calibrate the maps' covariance on
// (docs/fusion.md, "Calibrated covariances").

#include <cstddef>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace csipos::model {

/// The indices in [0, num_rows) of the `num_held` held-back rows, ascending. The recording is
/// cut into `num_stretches` equal stretches and the last rows of each are held back, as evenly
/// as whole rows allow. One stretch holds back the file's tail: rows recorded after every
/// training row, but of one corner of the room (a walk's last minutes stay near where it
/// ended). Several spread the held-back rows over the whole walk, so they stand in for a later
/// recording of the whole area, as a test walk is. 0 stretches: num_held of them, one row each -
/// every (num_rows / num_held)-th row, for test rows dealt out of the survey itself (neighbours
/// of training rows); more stretches than num_held count as num_held. Requires num_held <=
/// num_rows and num_stretches >= 0.
std::vector<std::size_t> held_back_rows(std::size_t num_rows, std::size_t num_held, int num_stretches);

/// Ascending row numbers as half-open ranges, flat: {first0, end0, first1, end1, ...}; a run of
/// consecutive numbers is one range.
std::vector<std::int64_t> row_ranges(std::span<const std::int64_t> rows);

/// The index of the range of `ranges` (row_ranges' form, ascending) that holds `row`, or -1:
/// a binary search on the ranges' ends.
std::ptrdiff_t range_of(std::span<const std::int64_t> ranges, std::int64_t row);

}  // namespace csipos::model
