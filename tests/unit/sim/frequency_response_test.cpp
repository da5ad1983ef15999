// SPDX-License-Identifier: MIT
#include "csipos/core/rng.h"
#include "csipos/core/units.h"
#include "csipos/sim/channel_model.h"
#include "csipos/sim/frequency_response.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace csipos::sim {
namespace {

// Float output with phase advanced in 8-tone blocks from a double start: relative error stays
// near 1e-6; 1e-5 leaves margin and still catches any wrong frequency or sign.
constexpr double relative_tolerance = 1e-5;

TEST(frequency_response, single_path_is_a_times_exp_minus_j_2pi_f_tau) {
  for (double bandwidth : {20e6, 80e6}) {
    const auto n = vht_numerology(bandwidth, 5.21e9);
    ray_set rays(1);
    const double a = 0.0123, d = 7.345678;
    const auto k = rays.add(ray_kind::direct, 0, 0.0, {});
    rays.length_m(k)[0] = d;
    rays.amplitude(k)[0] = a;
    std::vector<cf32> h(static_cast<std::size_t>(n.num_subcarriers));
    synthesize_frequency_response(rays, n, 1, 1, h);
    const double tau = d / speed_of_light_m_per_s;
    std::vector<bool> used(h.size(), false);
    for (int i : n.used_subcarriers) used[i] = true;
    for (int i = 0; i < n.num_subcarriers; ++i) {
      if (!used[i]) {
        EXPECT_EQ(h[i], cf32(0.0f)) << i;
        continue;
      }
      const double f = subcarrier_frequency_hz(n, i);
      const cf64 expected = std::polar(a, -two_pi * std::fmod(f * tau, 1.0));
      EXPECT_NEAR(std::abs(cf64(h[i]) - expected) / a, 0.0, relative_tolerance) << i;
    }
  }
}

// Many rays of every phase quadrant, a count that is not a multiple of the chains the
// accumulation runs side by side (4, 2, 1): the sum equals the direct double-precision sum.
TEST(frequency_response, many_rays_equal_the_direct_sum_of_exponentials) {
  const auto n = vht_numerology(80e6, 5.21e9);
  rng r(5);
  for (const std::size_t count : {1u, 2u, 3u, 5u, 67u}) {
    ray_set rays(4);
    for (std::size_t k = 0; k < count; ++k) {
      const auto id = rays.add(ray_kind::direct, 0, two_pi * r.uniform() - std::numbers::pi, {});
      for (std::size_t pair = 0; pair < 4; ++pair) {
        rays.length_m(id)[pair] = 1.0 + 30.0 * r.uniform();
        rays.amplitude(id)[pair] = 0.001 + r.uniform();
      }
    }
    std::vector<cf32> h(static_cast<std::size_t>(n.num_subcarriers) * 4);
    synthesize_frequency_response(rays, n, 2, 2, h);
    for (const int i : n.used_subcarriers) {
      const double f = subcarrier_frequency_hz(n, i);
      for (std::size_t pair = 0; pair < 4; ++pair) {
        cf64 expected = 0.0;
        double scale = 0.0;
        for (std::size_t k = 0; k < count; ++k) {
          const double a = rays.amplitude(k)[pair];
          expected += std::polar(a, rays.phase_rad(k) - two_pi * std::fmod(f * rays.length_m(k)[pair] / speed_of_light_m_per_s, 1.0));
          scale += a;
        }
        ASSERT_NEAR(std::abs(cf64(h[static_cast<std::size_t>(i) * 4 + pair]) - expected) / scale, 0.0, relative_tolerance)
            << count << " rays, tone " << i << ", pair " << pair;
      }
    }
  }
}

TEST(frequency_response, is_linear_in_the_rays_and_keeps_pairs_apart) {
  const auto n = vht_numerology(80e6);
  rng r(3);
  ray_set both(2), first(2), second(2);
  for (int p = 0; p < 2; ++p) {
    auto& target = p == 0 ? first : second;
    const double phase = r.uniform(0, 6);
    const auto kb = both.add(ray_kind::scattered, 0, phase, {});
    const auto kt = target.add(ray_kind::scattered, 0, phase, {});
    for (int q = 0; q < 2; ++q) {
      both.length_m(kb)[q] = target.length_m(kt)[q] = r.uniform(2, 20);
      both.amplitude(kb)[q] = target.amplitude(kt)[q] = r.uniform(0.001, 0.01);
    }
  }
  std::vector<cf32> h(512), h1(512), h2(512);
  synthesize_frequency_response(both, n, 2, 1, h);
  synthesize_frequency_response(first, n, 2, 1, h1);
  synthesize_frequency_response(second, n, 2, 1, h2);
  for (std::size_t i = 0; i < h.size(); ++i) {
    EXPECT_NEAR(std::abs(h[i] - h1[i] - h2[i]), 0.0, 1e-7);
  }
}

TEST(frequency_response, channel_is_reciprocal) {
  // Swap the UE and a single-antenna AP at the same height: the channel must not change.
  scenario s = preset("lab-los");
  s.people.count = 0;
  // The cluster layout is drawn for an AP placement: swapping the ends draws another one.
  // Reciprocity is a property of the geometric part.
  s.clusters.enabled = false;
  s.ue.num_tx = 1;
  s.aps[0].num_rx = 1;
  const vec3 a{2.0, 2.5, s.ue.height_m}, b{3.5, 4.9, s.ue.height_m};
  auto channel = [&](const vec3& ap, const vec3& ue) {
    scenario t = s;
    t.aps[0].position_m = ap;
    t.area = {0.1, 0.1, 5.9, 6.9};
    const channel_model model(t, 1, 0, 1.0);
    std::vector<cf32> h(256);
    ray_set scratch;
    model.clean_csi(0, pose{ue.x, ue.y, 0.3, 0.0}, h, scratch);
    return h;
  };
  const auto forward = channel(a, b), backward = channel(b, a);
  double scale = 0.0;
  for (auto x : forward) scale = std::max(scale, double(std::abs(x)));
  for (std::size_t i = 0; i < forward.size(); ++i) {
    EXPECT_NEAR(std::abs(forward[i] - backward[i]) / scale, 0.0, relative_tolerance) << i;
  }
}

TEST(frequency_response, array_geometry_is_half_wavelength_ula) {
  const scenario s = preset("lab-los");
  const auto rx = ap_antenna_positions(s, 0);
  ASSERT_EQ(rx.size(), 4u);
  const double half_lambda = 0.5 * wavelength_m(5.21e9);
  for (std::size_t n = 1; n < rx.size(); ++n) EXPECT_NEAR(distance(rx[n], rx[n - 1]), half_lambda, 1e-12);
  // Centred on the configured position.
  EXPECT_NEAR(distance((rx[0] + rx[3]) * 0.5, s.aps[0].position_m), 0.0, 1e-12);
  // A vertical array stacks its elements along z.
  scenario v = s;
  v.aps[0].array_tilt_rad = std::numbers::pi / 2;
  const auto vertical = ap_antenna_positions(v, 0);
  EXPECT_NEAR(vertical[1].z - vertical[0].z, half_lambda, 1e-12);
  EXPECT_NEAR(vertical[1].y - vertical[0].y, 0.0, 1e-12);
  // UE antennas lie across the heading.
  const auto tx = ue_antenna_positions(s, pose{2.0, 3.0, 0.0, 0.0});
  EXPECT_NEAR(tx[0].x, tx[1].x, 1e-12);
  EXPECT_NEAR(std::abs(tx[0].y - tx[1].y), s.ue.antenna_spacing_m, 1e-12);
}

}  // namespace
}  // namespace csipos::sim
