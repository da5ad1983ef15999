// SPDX-License-Identifier: MIT
#include "csipos/core/error.h"
#include "csipos/core/rng.h"
#include "csipos/fusion/position_tracker.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace csipos::fusion {
namespace {

using testing::HasSubstr;

struct fix_out {
  std::vector<double> p = std::vector<double>(2), c = std::vector<double>(4);
  track_step step = track_step::started;
  bool continued = false;
};

fix_out feed(position_tracker& t, double time_s, double x, double y, double var) {
  fix_out o;
  const std::vector<double> z{x, y}, r{var, 0.0, 0.0, var};
  o.step = t.update(time_s, z, r, o.p, o.c);
  o.continued = o.step == track_step::continued;
  return o;
}

// With no acceleration noise and a known zero velocity, the filter is the running mean: after n
// equal-variance fixes its estimate is their mean, its variance R / n.
TEST(position_tracker, a_still_device_with_known_zero_velocity_gives_the_running_mean) {
  position_tracker t({.acceleration_psd_m2_s3 = 0.0, .initial_speed_sd_m_s = 0.0, .max_gap_s = 10.0}, 2);
  rng r(3);
  double sx = 0.0, sy = 0.0;
  for (int n = 1; n <= 50; ++n) {
    const double x = 2.0 + 0.3 * r.normal(), y = -1.0 + 0.3 * r.normal();
    sx += x, sy += y;
    const auto o = feed(t, 0.1 * n, x, y, 0.09);
    EXPECT_EQ(o.continued, n > 1);
    ASSERT_NEAR(o.p[0], sx / n, 1e-12);
    ASSERT_NEAR(o.p[1], sy / n, 1e-12);
    ASSERT_NEAR(o.c[0], 0.09 / n, 1e-12);
    ASSERT_NEAR(o.c[1], 0.0, 1e-15);
  }
}

// Noise-free fixes on a straight line at constant speed: after two fixes the constant-velocity
// model knows the line (up to the prior's weight), then follows it exactly.
TEST(position_tracker, follows_a_constant_velocity_path_exactly) {
  position_tracker t({.acceleration_psd_m2_s3 = 0.0, .initial_speed_sd_m_s = 1e4, .max_gap_s = 10.0}, 2);
  for (int k = 0; k < 20; ++k) {
    const double time = 0.05 * k;
    const auto o = feed(t, time, 1.0 + 0.8 * time, 3.0 - 0.4 * time, 1e-8);
    if (k >= 2) {
      EXPECT_NEAR(o.p[0], 1.0 + 0.8 * time, 1e-6);
      EXPECT_NEAR(o.p[1], 3.0 - 0.4 * time, 1e-6);
      EXPECT_NEAR(t.velocity()[0], 0.8, 1e-4);
      EXPECT_NEAR(t.velocity()[1], -0.4, 1e-4);
    }
  }
}

// Smoothing is the point: on a noisy walk the tracked error is well below the per-fix error.
TEST(position_tracker, tracking_a_noisy_walk_reduces_the_error) {
  position_tracker t({}, 2);
  rng r(11);
  double raw = 0.0, tracked = 0.0;
  int n = 0;
  for (int k = 0; k < 2000; ++k) {
    const double time = 0.02 * k, x = std::cos(0.2 * time) * 3.0, y = std::sin(0.2 * time) * 3.0;  // 0.6 m/s
    const double zx = x + 0.3 * r.normal(), zy = y + 0.3 * r.normal();
    const auto o = feed(t, time, zx, zy, 0.09);
    if (k < 100) continue;
    raw += std::hypot(zx - x, zy - y), tracked += std::hypot(o.p[0] - x, o.p[1] - y), ++n;
  }
  EXPECT_LT(tracked / n, 0.4 * raw / n);
}

TEST(position_tracker, restarts_after_a_gap_and_passes_a_late_fix_through) {
  position_tracker t({.max_gap_s = 1.0}, 2);
  EXPECT_EQ(feed(t, 10.0, 0.0, 0.0, 0.01).step, track_step::started);
  EXPECT_EQ(feed(t, 10.5, 0.1, 0.0, 0.01).step, track_step::continued);
  const auto gap = feed(t, 12.0, 5.0, 5.0, 0.04);
  EXPECT_EQ(gap.step, track_step::started);
  EXPECT_EQ(gap.p, (std::vector<double>{5.0, 5.0}));
  EXPECT_EQ(gap.c, (std::vector<double>{0.04, 0.0, 0.0, 0.04}));
  // A packet fused after a later one: passed through, the track untouched.
  const auto late = feed(t, 11.9, 1.0, 1.0, 0.09);
  EXPECT_EQ(late.step, track_step::out_of_order);
  EXPECT_EQ(late.p, (std::vector<double>{1.0, 1.0}));
  const auto next = feed(t, 12.1, 5.0, 5.0, 0.04);
  EXPECT_EQ(next.step, track_step::continued);
  EXPECT_NEAR(next.p[0], 5.0, 1e-9);  // as if the late fix had not come
}

// The outputs may be the inputs' memory (the service filters a fix in place).
TEST(position_tracker, updates_in_place) {
  position_tracker a({}, 3), b({}, 3);
  std::vector<double> z{1.0, 2.0, 0.5}, r{0.04, 0.01, 0.0, 0.01, 0.09, 0.0, 0.0, 0.0, 0.25};
  std::vector<double> p(3), c(9);
  for (int k = 0; k < 5; ++k) {
    z[0] += 0.05;
    auto zi = z, ri = r;
    a.update(0.1 * k, z, r, p, c);
    b.update(0.1 * k, zi, ri, zi, ri);
    EXPECT_EQ(zi, p);
    EXPECT_EQ(ri, c);
  }
}

TEST(position_tracker, validates_its_config) {
  EXPECT_THAT([] { position_tracker({.max_gap_s = 0.0}, 2); },
              testing::ThrowsMessage<error>(HasSubstr("tracker_config::max_gap_s = 0")));
  EXPECT_THAT([] { position_tracker({.acceleration_psd_m2_s3 = -1.0}, 2); },
              testing::ThrowsMessage<error>(HasSubstr("tracker_config::acceleration_psd_m2_s3 = -1")));
  EXPECT_THAT([] { position_tracker({.initial_speed_sd_m_s = -0.5}, 2); },
              testing::ThrowsMessage<error>(HasSubstr("tracker_config::initial_speed_sd_m_s = -0.5")));
  EXPECT_THAT([] { position_tracker({}, 4); }, testing::ThrowsMessage<error>(HasSubstr("4 dimensions")));
}

}  // namespace
}  // namespace csipos::fusion
