// SPDX-License-Identifier: MIT
#include "csipos/core/md_span.h"

#include <gtest/gtest.h>

#include <numeric>
#include <vector>

namespace csipos {
namespace {

TEST(md_span, row_major_offsets) {
  std::vector<int> data(2 * 3 * 4);
  std::iota(data.begin(), data.end(), 0);
  md_span<int, 3> v(data, extents<3>{{2, 3, 4}});
  EXPECT_EQ(v(0, 0, 0), 0);
  EXPECT_EQ(v(0, 0, 3), 3);
  EXPECT_EQ(v(0, 1, 0), 4);
  EXPECT_EQ(v(1, 2, 3), 23);
  EXPECT_EQ(v[1](2, 3), 23);
  EXPECT_EQ(v[1].flat().size(), 12u);
}

TEST(md_span, out_of_range_index_is_an_internal_error) {
  std::vector<int> data(6);
  md_span<int, 2> v(data, extents<2>{{2, 3}});
  EXPECT_THROW(v(2, 0), internal_error);
  EXPECT_THROW(v(0, 3), internal_error);
  EXPECT_THROW((md_span<int, 2>(data, extents<2>{{2, 4}})), internal_error);
}

}  // namespace
}  // namespace csipos
