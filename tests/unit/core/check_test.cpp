// SPDX-License-Identifier: MIT
#include "csipos/core/check.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace csipos {
namespace {

TEST(check, failure_reports_file_line_condition_and_values) {
  const int a = 3, b = 4;
  EXPECT_THAT([&] { CSIPOS_CHECK_EQ(a, b); },
              testing::ThrowsMessage<internal_error>(testing::AllOf(
                  testing::HasSubstr("check_test.cpp:"), testing::HasSubstr("a == b"),
                  testing::HasSubstr("3 vs 4"))));
  EXPECT_THAT([&] { CSIPOS_CHECK(a > b, "a = {}", a); },
              testing::ThrowsMessage<internal_error>(testing::HasSubstr("'a > b' failed: a = 3")));
  EXPECT_NO_THROW(CSIPOS_CHECK(a < b));
}

}  // namespace
}  // namespace csipos
