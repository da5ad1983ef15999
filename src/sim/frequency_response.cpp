// SPDX-License-Identifier: MIT
#include "csipos/sim/frequency_response.h"

#include "csipos/core/check.h"
#include "csipos/core/units.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <span>
#include <vector>

namespace csipos::sim {
namespace {

// Tones advanced together. GCC's generic vectors lower to whatever the target has: two SSE
// registers on baseline x86-64, one AVX register in the avx2 clone below. (16 lanes spill.)
constexpr int lanes = 8;
typedef float lane_vector __attribute__((vector_size(lanes * sizeof(float))));
// The same vector at float alignment: loads and stores through it need no 32-byte alignment,
// which std::allocator does not promise for this type when the baseline TU lacks AVX.
typedef float unaligned_lane_vector
    __attribute__((vector_size(lanes * sizeof(float)), aligned(alignof(float))));

// Phase reduced to [-pi, pi]; cheaper than std::remainder and exact enough for |x| < 1e6.
double wrap(double x) { return x - two_pi * std::nearbyint(x / two_pi); }

}  // namespace

namespace detail {

// The first `lanes` values a exp(j (phase0 + k step)), k = 0 .. lanes - 1, of one ray and the
// rotation by `lanes` tones, from double precision (so the float round-off stays ~1e-6).
// Plain floats: a vector-typed member would make the struct 32-byte aligned, which the AVX2
// clone's aligned loads then assume of every element.
struct ray_start {
  float re[lanes], im[lanes];
  float block_re, block_im;
};

inline lane_vector load(const float* p) {
  lane_vector v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

// cos and sin of a phase already wrapped to [-pi, pi], to ~2e-14: reduction to |y| <= pi/4 by
// quadrant, then Taylor polynomials to degree 13/14 (error < 3e-14 at |y| = pi/4). Several times
// cheaper than std::cos + std::sin, which a packet calls thousands of times.
inline void sin_cos(double x, double& sin_x, double& cos_x) {
  // Also keeps NaN (a broken path length) away from the float-to-int conversion below.
  CSIPOS_CHECK(std::abs(x) <= 4.0, "phase {} not wrapped", x);
  const double quadrant = std::nearbyint(x * (2.0 / std::numbers::pi));
  const double y = x - quadrant * (std::numbers::pi / 2.0);
  const double y2 = y * y;
  const double sin_y =
      y * (1.0 + y2 * (-1.0 / 6 + y2 * (1.0 / 120 + y2 * (-1.0 / 5040 + y2 * (1.0 / 362880 +
          y2 * (-1.0 / 39916800 + y2 * (1.0 / 6227020800.0)))))));
  const double cos_y =
      1.0 + y2 * (-0.5 + y2 * (1.0 / 24 + y2 * (-1.0 / 720 + y2 * (1.0 / 40320 +
          y2 * (-1.0 / 3628800 + y2 * (1.0 / 479001600 + y2 * (-1.0 / 87178291200.0)))))));
  switch (static_cast<int>(quadrant) & 3) {
    case 0: sin_x = sin_y; cos_x = cos_y; break;
    case 1: sin_x = cos_y; cos_x = -sin_y; break;
    case 2: sin_x = -sin_y; cos_x = -cos_y; break;
    default: sin_x = -cos_y; cos_x = sin_y; break;
  }
}

inline ray_start start_ray(double a, double phase0, double step) {
  ray_start s;
  // Plain real arithmetic: std::complex<double> products go through __muldc3 (NaN rules).
  double rot_im, rot_re, z_im, z_re;
  sin_cos(step, rot_im, rot_re);
  sin_cos(phase0, z_im, z_re);
  z_re *= a;
  z_im *= a;
  for (int k = 0; k < lanes; ++k) {
    s.re[k] = static_cast<float>(z_re);
    s.im[k] = static_cast<float>(z_im);
    const double next_re = z_re * rot_re - z_im * rot_im;
    z_im = z_re * rot_im + z_im * rot_re;
    z_re = next_re;
  }
  // rot^lanes by repeated squaring (lanes = 2^3).
  double b_re = rot_re, b_im = rot_im;
  for (int k = 1; k < lanes; k *= 2) {
    const double next_re = b_re * b_re - b_im * b_im;
    b_im = 2.0 * b_re * b_im;
    b_re = next_re;
  }
  s.block_re = static_cast<float>(b_re);
  s.block_im = static_cast<float>(b_im);
  return s;
}

// Accumulates rays over `num_blocks` blocks of `lanes` tones:
// acc[t] += a exp(j (phase0 + t step)), t = 0 .. num_blocks * lanes - 1, for each ray.
// Each ray's recursion over blocks is a chain of dependent multiplies; two rays advance side by
// side so the chains overlap (the loop is latency-bound with one).
__attribute__((target_clones("avx2", "default"))) void accumulate_rays(
    std::span<const ray_start> rays, int num_blocks, unaligned_lane_vector* acc_re,
    unaligned_lane_vector* acc_im) {
  std::size_t r = 0;
  for (; r + 2 <= rays.size(); r += 2) {
    lane_vector z0_re = load(rays[r].re), z0_im = load(rays[r].im);
    lane_vector z1_re = load(rays[r + 1].re), z1_im = load(rays[r + 1].im);
    const float b0_re = rays[r].block_re, b0_im = rays[r].block_im;
    const float b1_re = rays[r + 1].block_re, b1_im = rays[r + 1].block_im;
    for (int block = 0; block < num_blocks; ++block) {
      acc_re[block] += z0_re + z1_re;
      acc_im[block] += z0_im + z1_im;
      const lane_vector n0_re = z0_re * b0_re - z0_im * b0_im;
      const lane_vector n0_im = z0_re * b0_im + z0_im * b0_re;
      const lane_vector n1_re = z1_re * b1_re - z1_im * b1_im;
      const lane_vector n1_im = z1_re * b1_im + z1_im * b1_re;
      z0_re = n0_re;
      z0_im = n0_im;
      z1_re = n1_re;
      z1_im = n1_im;
    }
  }
  for (; r < rays.size(); ++r) {
    lane_vector z_re = load(rays[r].re), z_im = load(rays[r].im);
    const float b_re = rays[r].block_re, b_im = rays[r].block_im;
    for (int block = 0; block < num_blocks; ++block) {
      acc_re[block] += z_re;
      acc_im[block] += z_im;
      const lane_vector next_re = z_re * b_re - z_im * b_im;
      const lane_vector next_im = z_re * b_im + z_im * b_re;
      z_re = next_re;
      z_im = next_im;
    }
  }
}

}  // namespace detail

void synthesize_frequency_response(const ray_set& rays, const ofdm_numerology& numerology,
                                   int num_rx, int num_tx, std::span<cf32> csi) {
  const int w = numerology.num_subcarriers;
  const std::size_t num_pairs = static_cast<std::size_t>(num_rx) * static_cast<std::size_t>(num_tx);
  CSIPOS_CHECK_EQ(csi.size(), static_cast<std::size_t>(w) * num_pairs);
  CSIPOS_CHECK_EQ(rays.num_pairs(), num_pairs);
  std::fill(csi.begin(), csi.end(), cf32(0.0f));
  const auto& used = numerology.used_subcarriers;
  if (used.empty()) return;

  // Tones first..last in blocks of `lanes`; untrained tones in between are computed and dropped.
  const int first = used.front(), last = used.back();
  const int num_blocks = (last - first + lanes) / lanes;
  std::vector<unaligned_lane_vector> acc_re(static_cast<std::size_t>(num_blocks));
  std::vector<unaligned_lane_vector> acc_im(static_cast<std::size_t>(num_blocks));
  const double f_first = subcarrier_frequency_hz(numerology, first);
  const double k_phase = -two_pi / speed_of_light_m_per_s;

  thread_local std::vector<detail::ray_start> starts;
  starts.resize(rays.size());
  for (std::size_t pair = 0; pair < num_pairs; ++pair) {
    std::fill(acc_re.begin(), acc_re.end(), unaligned_lane_vector{});
    std::fill(acc_im.begin(), acc_im.end(), unaligned_lane_vector{});
    for (std::size_t r = 0; r < rays.size(); ++r) {
      const double d = rays.length_m(r)[pair];
      // Reduce the large start phase (~500 rad) in double before anything goes to float.
      const double phase0 = wrap(rays.phase_rad(r) + k_phase * f_first * d);
      const double step = wrap(k_phase * numerology.subcarrier_spacing_hz * d);
      starts[r] = detail::start_ray(rays.amplitude(r)[pair], phase0, step);
    }
    detail::accumulate_rays(starts, num_blocks, acc_re.data(), acc_im.data());
    for (int i : used) {
      const int t = i - first;
      csi[static_cast<std::size_t>(i) * num_pairs + pair] =
          cf32(acc_re[t / lanes][t % lanes], acc_im[t / lanes][t % lanes]);
    }
  }
}

}  // namespace csipos::sim
