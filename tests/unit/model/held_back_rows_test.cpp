// SPDX-License-Identifier: MIT
#include "csipos/model/held_back_rows.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

namespace csipos::model {
namespace {

TEST(held_back_rows, one_stretch_is_the_files_tail) {
  const std::vector<std::size_t> tail{7, 8, 9};
  EXPECT_EQ(held_back_rows(10, 3, 1), tail);
  EXPECT_TRUE(held_back_rows(10, 0, 1).empty());
}

TEST(held_back_rows, each_stretch_gives_its_last_rows_and_the_counts_add_up) {
  // 400 rows, 100 held, 20 stretches of 20: rows 15-19, 35-39, ..., 395-399.
  const auto rows = held_back_rows(400, 100, 20);
  ASSERT_EQ(rows.size(), 100u);
  for (std::size_t i = 0; i < rows.size(); ++i) EXPECT_EQ(rows[i], 20 * (i / 5) + 15 + i % 5);
  // Counts that do not divide: 1,003 rows, 101 held in 7 stretches; every stretch holds 14 or
  // 15, the last row is held, and the rows ascend.
  const auto uneven = held_back_rows(1003, 101, 7);
  ASSERT_EQ(uneven.size(), 101u);
  EXPECT_EQ(uneven.back(), 1002u);
  for (std::size_t i = 1; i < uneven.size(); ++i) EXPECT_LT(uneven[i - 1], uneven[i]);
  for (std::size_t s = 0; s < 7; ++s) {
    std::size_t in_stretch = 0;
    for (const auto r : uneven) in_stretch += r >= s * 1003 / 7 && r < (s + 1) * 1003 / 7;
    EXPECT_TRUE(in_stretch == 14 || in_stretch == 15) << "stretch " << s << " holds " << in_stretch;
  }
}

TEST(held_back_rows, no_stretches_hold_back_one_row_in_every_stretch_of_its_share) {
  // 100 of 1,000: rows 9, 19, ..., 999; their neighbours all train.
  const auto rows = held_back_rows(1000, 100, 0);
  ASSERT_EQ(rows.size(), 100u);
  for (std::size_t i = 0; i < rows.size(); ++i) EXPECT_EQ(rows[i], 10 * i + 9);
  EXPECT_TRUE(held_back_rows(1000, 0, 0).empty());
  // More stretches than rows to hold: one row each, all of them held.
  const auto few = held_back_rows(101, 50, 200);
  ASSERT_EQ(few.size(), 50u);
  EXPECT_EQ(few, held_back_rows(101, 50, 0));
}

TEST(held_back_rows, row_ranges_join_consecutive_numbers) {
  const std::vector<std::int64_t> rows{3, 4, 5, 9, 11, 12};
  const std::vector<std::int64_t> ranges{3, 6, 9, 10, 11, 13};
  EXPECT_EQ(row_ranges(rows), ranges);
  EXPECT_TRUE(row_ranges({}).empty());
  // And back: each row's range, -1 between and beyond them.
  const std::pair<std::int64_t, std::ptrdiff_t> where[] = {{2, -1}, {3, 0}, {5, 0}, {6, -1}, {9, 1}, {10, -1}, {12, 2}, {13, -1}};
  for (const auto& [row, range] : where) EXPECT_EQ(range_of(ranges, row), range) << row;
}

}  // namespace
}  // namespace csipos::model
