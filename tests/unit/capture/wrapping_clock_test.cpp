// SPDX-License-Identifier: MIT
// A 32-bit NIC clock unwrapped: forward through its wrap, and a step back read as one.
#include "csipos/capture/wrapping_clock.h"

#include <gtest/gtest.h>

namespace csipos::capture {
namespace {

TEST(wrapping_clock, runs_on_through_the_wrap) {
  wrapping_clock c;
  EXPECT_EQ(c.next(0xFFFFFF00u), 4294967040.0);
  EXPECT_EQ(c.next(0x00000100u), 4294967296.0 + 256.0);  // wrapped: 512 ticks later
  EXPECT_EQ(c.next(0xC0000100u), 4294967296.0 + 256.0 + 3221225472.0);  // a forward gap of 3/4 of the range
}

// One record out of order (or a clock that restarted a moment back) is a step back, not a whole
// period forward that would move every later row.
TEST(wrapping_clock, a_small_step_back_is_a_step_back) {
  wrapping_clock c;
  EXPECT_EQ(c.next(1000u), 1000.0);
  EXPECT_EQ(c.next(900u), 900.0);
  EXPECT_EQ(c.next(1100u), 1100.0);
  wrapping_clock w;
  w.next(0x00000010u);
  EXPECT_EQ(w.next(0xFFFFFFF0u), -16.0);  // back across the wrap
}

}  // namespace
}  // namespace csipos::capture
