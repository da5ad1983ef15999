// SPDX-License-Identifier: MIT
#include "csipos/model/held_back_rows.h"

#include <algorithm>

#include "csipos/core/check.h"

namespace csipos::model {

std::vector<std::size_t> held_back_rows(std::size_t num_rows, std::size_t num_held, int num_stretches) {
  CSIPOS_CHECK(num_held <= num_rows && num_stretches >= 0);
  if (num_held == 0) return {};
  // More stretches than rows to hold would leave some holding none: no more than one per row.
  const auto k = num_stretches == 0 ? num_held : std::min(num_held, static_cast<std::size_t>(num_stretches));
  std::vector<std::size_t> rows;
  rows.reserve(num_held);
  for (std::size_t s = 0; s < k; ++s) {
    // Stretch s is [s N / K, (s + 1) N / K); it holds back its last (s + 1) H / K - s H / K rows,
    // so the counts add up to H exactly and differ by at most one.
    const std::size_t end = (s + 1) * num_rows / k;
    const std::size_t held = (s + 1) * num_held / k - s * num_held / k;
    const std::size_t begin = (s * num_rows) / k;
    const std::size_t first = end - std::min(held, end - begin);
    for (std::size_t i = first; i < end; ++i) rows.push_back(i);
  }
  return rows;
}

std::vector<std::int64_t> row_ranges(std::span<const std::int64_t> rows) {
  std::vector<std::int64_t> out;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (out.empty() || rows[i] != out.back()) {
      out.push_back(rows[i]);
      out.push_back(rows[i] + 1);
    } else {
      out.back() = rows[i] + 1;
    }
  }
  return out;
}

std::ptrdiff_t range_of(std::span<const std::int64_t> ranges, std::int64_t row) {
  // The first range whose end lies past the row is the only one that can hold it.
  std::size_t lo = 0, hi = ranges.size() / 2;
  while (lo < hi) {
    const std::size_t mid = (lo + hi) / 2;
    if (ranges[2 * mid + 1] <= row) lo = mid + 1;
    else hi = mid;
  }
  return lo < ranges.size() / 2 && ranges[2 * lo] <= row ? static_cast<std::ptrdiff_t>(lo) : -1;
}

}  // namespace csipos::model
