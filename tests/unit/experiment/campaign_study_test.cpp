// SPDX-License-Identifier: MIT
#include "csipos/experiment/campaign_study.h"

#include <gtest/gtest.h>

#include <cmath>

namespace csipos::experiment {
namespace {

// An error falling as n^-1/2 through the last two points: the rows for a target are the closed
// form n = n_b (e_b / target)^2, whatever came before them.
TEST(campaign_study, rows_for_follows_the_power_law_of_the_last_doubling) {
  campaign_study s;
  s.points = {{1000, 1, 99.0, 3.0}, {16000, 10, 20.0, 2.0}, {64000, 40, 10.0, std::nullopt}};
  const auto n = rows_for(s, 5.0);
  ASSERT_TRUE(n.has_value());
  EXPECT_NEAR(*n, 256000.0, 1e-6);
  EXPECT_NEAR(*rows_for(s, 10.0), 64000.0, 1e-6);
}

TEST(campaign_study, no_rows_when_the_error_did_not_fall) {
  campaign_study s;
  s.points = {{32000, 1, 10.0, 5.0}, {64000, 2, 10.0, 6.0}};
  EXPECT_FALSE(rows_for(s, 5.0).has_value());
  s.points = {{32000, 1, 10.0, 5.0}, {64000, 2, 12.0, 6.0}};
  EXPECT_FALSE(rows_for(s, 5.0).has_value());
  s.points.resize(1);
  EXPECT_FALSE(rows_for(s, 5.0).has_value());
}

// The study's own table: by rows, errors falling with them, and named where it is written up.
TEST(campaign_study, the_two_ap_room_has_its_measured_study) {
  EXPECT_FALSE(campaign_study_of("lab-los").has_value());
  const auto s = campaign_study_of("livingroom-multipoint");
  ASSERT_TRUE(s.has_value());
  ASSERT_GE(s->points.size(), 2u);
  for (std::size_t i = 1; i < s->points.size(); ++i) {
    EXPECT_LT(s->points[i - 1].rows, s->points[i].rows);
    EXPECT_GT(s->points[i - 1].paper_method_cm, s->points[i].paper_method_cm);
    if (s->points[i].invariant_cm) EXPECT_GT(s->points[i - 1].invariant_cm.value(), *s->points[i].invariant_cm);
    EXPECT_LT(s->points[i - 1].train_s, s->points[i].train_s);
  }
  EXPECT_EQ(s->where, "docs/accuracy.md, \"Campaign length\"");
}

}  // namespace
}  // namespace csipos::experiment
