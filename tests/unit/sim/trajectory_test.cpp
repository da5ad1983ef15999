// SPDX-License-Identifier: MIT
#include "csipos/core/error.h"
#include "csipos/sim/trajectory.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace csipos::sim {
namespace {

const area_rect area{1.0, 2.0, 3.5, 5.8};

TEST(trajectory, random_walk_stays_inside_with_bounded_steps) {
  rng r(1);
  trajectory_config c;
  const auto walk = random_walk_trajectory(area, 20000, c, r);
  ASSERT_EQ(walk.size(), 20000u);
  const double step = c.speed_m_per_s / c.packet_rate_hz;
  for (std::size_t i = 0; i < walk.size(); ++i) {
    ASSERT_GE(walk[i].x_m, area.x_min);
    ASSERT_LE(walk[i].x_m, area.x_max);
    ASSERT_GE(walk[i].y_m, area.y_min);
    ASSERT_LE(walk[i].y_m, area.y_max);
    if (i > 0) {
      ASSERT_LE(std::hypot(walk[i].x_m - walk[i - 1].x_m, walk[i].y_m - walk[i - 1].y_m), step + 1e-12);
      ASSERT_NEAR(walk[i].time_s - walk[i - 1].time_s, 1.0 / c.packet_rate_hz, 1e-9);
    }
  }
}

TEST(trajectory, long_random_walk_covers_the_area_evenly) {
  rng r(2);
  trajectory_config c;
  const auto walk = random_walk_trajectory(area, 200000, c, r);
  // 4 x 4 cells; each must hold 1/16 of the samples within +-35 % (a walk's samples are strongly
  // correlated, so the bound is loose but still fails for a centre-biased or stuck walk).
  int counts[4][4] = {};
  for (const auto& p : walk) {
    const int i = std::min(3, static_cast<int>((p.x_m - area.x_min) / area.width() * 4));
    const int j = std::min(3, static_cast<int>((p.y_m - area.y_min) / area.depth() * 4));
    ++counts[i][j];
  }
  for (auto& row : counts) {
    for (int n : row) EXPECT_NEAR(n / (walk.size() / 16.0), 1.0, 0.35);
  }
}

TEST(trajectory, robot_turns_in_place_between_legs) {
  rng r(3);
  const auto walk = random_walk_trajectory(area, 5000, trajectory_config{}, r);
  int turning = 0;
  for (std::size_t i = 1; i < walk.size(); ++i) {
    if (walk[i].x_m == walk[i - 1].x_m && walk[i].y_m == walk[i - 1].y_m) ++turning;
  }
  EXPECT_GT(turning, 50);
}

TEST(trajectory, polyline_is_evenly_spaced_from_first_to_last_waypoint) {
  const std::vector<point2> square{{0, 0}, {1, 0}, {1, 1}};
  const auto path = polyline_trajectory(square, 201, trajectory_config{});
  ASSERT_EQ(path.size(), 201u);
  EXPECT_DOUBLE_EQ(path.front().x_m, 0.0);
  EXPECT_NEAR(path.back().x_m, 1.0, 1e-12);
  EXPECT_NEAR(path.back().y_m, 1.0, 1e-12);
  EXPECT_NEAR(path[50].x_m, 0.5, 1e-12);
  EXPECT_NEAR(path[50].heading_rad, 0.0, 1e-12);
  EXPECT_NEAR(path[150].heading_rad, M_PI / 2, 1e-12);
}

TEST(trajectory, vip_and_rectangle_stay_inside_the_inset_area) {
  for (const auto& w : {vip_waypoints(area, 0.2), rectangle_waypoints(area, 0.2)}) {
    for (const auto& p : w) {
      EXPECT_GE(p.x, area.x_min + 0.2 - 1e-12);
      EXPECT_LE(p.x, area.x_max - 0.2 + 1e-12);
      EXPECT_GE(p.y, area.y_min + 0.2 - 1e-12);
      EXPECT_LE(p.y, area.y_max - 0.2 + 1e-12);
    }
  }
  EXPECT_EQ(rectangle_waypoints(area, 0.2).size(), 5u);
}

TEST(trajectory, holdout_picks_distinct_sorted_indices) {
  rng r(4);
  const auto rows = random_holdout(1000, 0.2, r);
  ASSERT_EQ(rows.size(), 200u);
  EXPECT_TRUE(std::is_sorted(rows.begin(), rows.end()));
  EXPECT_EQ(std::set<std::size_t>(rows.begin(), rows.end()).size(), 200u);
  EXPECT_LT(rows.back(), 1000u);
}

TEST(trajectory, validator_names_each_invalid_field) {
  auto expect_invalid = [](trajectory_config c, const char* field) {
    EXPECT_THAT([&] { validate(c, area); }, testing::ThrowsMessage<error>(testing::HasSubstr(field)));
  };
  EXPECT_NO_THROW(validate(trajectory_config{}, area));
  expect_invalid({.speed_m_per_s = 0}, "speed_m_per_s");
  expect_invalid({.packet_rate_hz = -1}, "packet_rate_hz");
  expect_invalid({.turn_rate_rad_per_s = 0}, "turn_rate_rad_per_s");
  expect_invalid({.mean_leg_m = std::nan("")}, "mean_leg_m");
  expect_invalid({.inset_m = 2.0}, "inset_m");
  EXPECT_THAT([] { trajectory_kind_from_string("zigzag"); },
              testing::ThrowsMessage<error>(testing::HasSubstr("unknown trajectory kind 'zigzag'")));
}

}  // namespace
}  // namespace csipos::sim

namespace csipos::sim {
namespace {

TEST(trajectory, uniform_positions_cover_the_area_independently) {
  rng r(3);
  trajectory_config c;
  c.kind = trajectory_kind::uniform;
  const auto poses = uniform_trajectory(area, 8000, c, r);
  ASSERT_EQ(poses.size(), 8000u);
  double mean_x = 0.0, mean_step = 0.0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    ASSERT_GE(poses[i].x_m, area.x_min);
    ASSERT_LE(poses[i].x_m, area.x_max);
    ASSERT_GE(poses[i].y_m, area.y_min);
    ASSERT_LE(poses[i].y_m, area.y_max);
    mean_x += poses[i].x_m / 8000.0;
    if (i > 0) mean_step += std::hypot(poses[i].x_m - poses[i - 1].x_m, poses[i].y_m - poses[i - 1].y_m) / 7999.0;
  }
  // Uniform: the mean sits at the centre (std of the mean = 2.5 / sqrt(12 * 8000) = 0.008 m);
  // independent: consecutive poses are about a mean inter-point distance apart (~1.2 m here),
  // not one path step.
  EXPECT_NEAR(mean_x, 0.5 * (area.x_min + area.x_max), 0.04);
  EXPECT_GT(mean_step, 0.8);
  EXPECT_EQ(trajectory_kind_from_string("uniform"), trajectory_kind::uniform);
}

}  // namespace
}  // namespace csipos::sim
