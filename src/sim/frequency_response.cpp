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

// x rounded to the nearest integer (ties to even) for |x| < 2^51, inline: adding and removing
// 1.5 * 2^52 leaves no fraction bits (round-to-nearest, the default mode; no -ffast-math, so the
// compiler keeps both operations). Baseline x86-64 has no rounding instruction, and std::nearbyint
// was a libm call per use, four per ray and antenna pair.
inline double round_nearest(double x) {
  constexpr double shift = 6755399441055744.0;  // 1.5 * 2^52
  return (x + shift) - shift;
}

// Phase reduced to [-pi, pi]; cheaper than std::remainder and exact enough for |x| < 1e6.
inline double wrap(double x) { return x - two_pi * round_nearest(x / two_pi); }

}  // namespace

namespace detail {

// Every ray's first `lanes` values a exp(j (phase0 + k step)), k = 0 .. lanes - 1, for one
// antenna pair, and its rotation by `lanes` tones, from double precision (so the float round-off
// stays ~1e-6). Ray-major: ray r's lanes at [r * lanes, (r + 1) * lanes).
struct ray_starts {
  std::vector<float> re, im;              // [rays, lanes]
  std::vector<float> block_re, block_im;  // [rays]
  void resize(std::size_t n) {
    re.resize(n * lanes), im.resize(n * lanes), block_re.resize(n), block_im.resize(n);
  }
};

__attribute__((always_inline)) inline lane_vector load(const float* p) {
  lane_vector v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

// cos and sin of a phase already wrapped to [-pi, pi], to ~2e-14: reduction to |y| <= pi/4 by
// quadrant, then Taylor polynomials to degree 13/14 (error < 3e-14 at |y| = pi/4). Branch-free
// (the quadrant picks by selects), so a loop over rays vectorises: several times cheaper than
// std::cos + std::sin, which a packet would call thousands of times.
__attribute__((always_inline)) inline void sin_cos(double x, double& sin_x, double& cos_x) {
  const double quadrant = round_nearest(x * (2.0 / std::numbers::pi));
  const double y = x - quadrant * (std::numbers::pi / 2.0);
  const double y2 = y * y;
  const double sin_y =
      y * (1.0 + y2 * (-1.0 / 6 + y2 * (1.0 / 120 + y2 * (-1.0 / 5040 + y2 * (1.0 / 362880 +
          y2 * (-1.0 / 39916800 + y2 * (1.0 / 6227020800.0)))))));
  const double cos_y =
      1.0 + y2 * (-0.5 + y2 * (1.0 / 24 + y2 * (-1.0 / 720 + y2 * (1.0 / 40320 +
          y2 * (-1.0 / 3628800 + y2 * (1.0 / 479001600 + y2 * (-1.0 / 87178291200.0)))))));
  // Quadrant q: (sin, cos) = (s, c), (c, -s), (-s, -c), (-c, s) for q = 0, 1, 2, 3.
  const int q = static_cast<int>(quadrant);
  const double a = (q & 1) ? cos_y : sin_y, b = (q & 1) ? sin_y : cos_y;
  sin_x = (q & 2) ? -a : a;
  cos_x = ((q + 1) & 2) ? -b : b;
}

// The starts of n rays from their amplitudes, first-tone phases and per-tone phase steps (both
// wrapped to [-pi, pi] [rad]). One iteration per ray with no branch: vectorised across rays.
__attribute__((target_clones("avx512f", "avx2", "default"))) void start_rays(std::size_t n, const double* amplitude,
                                                                             const double* phase0, const double* step,
                                                                             ray_starts& out) {
  float* re = out.re.data();
  float* im = out.im.data();
  for (std::size_t r = 0; r < n; ++r) {
    // Plain real arithmetic: std::complex<double> products go through __muldc3 (NaN rules).
    double rot_im, rot_re, z_im, z_re;
    sin_cos(step[r], rot_im, rot_re);
    sin_cos(phase0[r], z_im, z_re);
    z_re *= amplitude[r];
    z_im *= amplitude[r];
    // z rot^k for k = 0 .. 7 as a tree (z and z rot, then times rot^2, then times rot^4): three
    // dependent products instead of seven.
    static_assert(lanes == 8);
    double p_re[lanes], p_im[lanes];
    p_re[0] = z_re, p_im[0] = z_im;
    p_re[1] = z_re * rot_re - z_im * rot_im, p_im[1] = z_re * rot_im + z_im * rot_re;
    const double r2_re = rot_re * rot_re - rot_im * rot_im, r2_im = 2.0 * rot_re * rot_im;
    for (int k = 0; k < 2; ++k) {
      p_re[k + 2] = p_re[k] * r2_re - p_im[k] * r2_im, p_im[k + 2] = p_re[k] * r2_im + p_im[k] * r2_re;
    }
    const double r4_re = r2_re * r2_re - r2_im * r2_im, r4_im = 2.0 * r2_re * r2_im;
    for (int k = 0; k < 4; ++k) {
      p_re[k + 4] = p_re[k] * r4_re - p_im[k] * r4_im, p_im[k + 4] = p_re[k] * r4_im + p_im[k] * r4_re;
    }
    for (int k = 0; k < lanes; ++k) {
      re[r * lanes + static_cast<std::size_t>(k)] = static_cast<float>(p_re[k]);
      im[r * lanes + static_cast<std::size_t>(k)] = static_cast<float>(p_im[k]);
    }
    // rot^lanes = (rot^4)^2.
    out.block_re[r] = static_cast<float>(r4_re * r4_re - r4_im * r4_im);
    out.block_im[r] = static_cast<float>(2.0 * r4_re * r4_im);
  }
}

// Accumulates rays [first, first + count) over `num_blocks` blocks of `lanes` tones:
// acc[t] += a exp(j (phase0 + t step)), t = 0 .. num_blocks * lanes - 1, for each ray.
// Each ray's recursion over blocks is a chain of dependent multiplies (about 8 cycles a step);
// `chains` rays advance side by side so the chains overlap: the loop is latency-bound with few.
// Always inlined: compiled on its own it would be baseline SSE2 code, whatever its caller's target.
template <int chains>
__attribute__((always_inline)) inline std::size_t accumulate_chains(const ray_starts& rays, std::size_t first, std::size_t count,
                                                                    int num_blocks, unaligned_lane_vector* acc_re,
                                                                    unaligned_lane_vector* acc_im) {
  std::size_t r = first;
  for (; r + chains <= first + count; r += chains) {
    lane_vector z_re[chains], z_im[chains];
    float b_re[chains], b_im[chains];
    for (int c = 0; c < chains; ++c) {
      const std::size_t ray = r + static_cast<std::size_t>(c);
      z_re[c] = load(rays.re.data() + ray * lanes), z_im[c] = load(rays.im.data() + ray * lanes);
      b_re[c] = rays.block_re[ray], b_im[c] = rays.block_im[ray];
    }
    for (int block = 0; block < num_blocks; ++block) {
      lane_vector sum_re = z_re[0], sum_im = z_im[0];
      for (int c = 1; c < chains; ++c) sum_re += z_re[c], sum_im += z_im[c];
      acc_re[block] += sum_re;
      acc_im[block] += sum_im;
      for (int c = 0; c < chains; ++c) {
        const lane_vector next_re = z_re[c] * b_re[c] - z_im[c] * b_im[c];
        z_im[c] = z_re[c] * b_im[c] + z_im[c] * b_re[c];
        z_re[c] = next_re;
      }
    }
  }
  return r - first;
}

// Four chains where AVX-512 gives 32 vector registers (four rays' state and rotations fit);
// two with AVX2's 16, where four spill.
__attribute__((target("avx512f,avx512vl"))) void accumulate_rays_avx512(const ray_starts& rays, std::size_t n, int num_blocks,
                                                                       unaligned_lane_vector* acc_re,
                                                                       unaligned_lane_vector* acc_im) {
  std::size_t done = accumulate_chains<4>(rays, 0, n, num_blocks, acc_re, acc_im);
  done += accumulate_chains<2>(rays, done, n - done, num_blocks, acc_re, acc_im);
  accumulate_chains<1>(rays, done, n - done, num_blocks, acc_re, acc_im);
}

__attribute__((target_clones("avx2", "default"))) void accumulate_rays_avx2(const ray_starts& rays, std::size_t n, int num_blocks,
                                                                           unaligned_lane_vector* acc_re,
                                                                           unaligned_lane_vector* acc_im) {
  const std::size_t done = accumulate_chains<2>(rays, 0, n, num_blocks, acc_re, acc_im);
  accumulate_chains<1>(rays, done, n - done, num_blocks, acc_re, acc_im);
}

void accumulate_rays(const ray_starts& rays, std::size_t n, int num_blocks, unaligned_lane_vector* acc_re,
                     unaligned_lane_vector* acc_im) {
  static const bool avx512 = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl");
  if (avx512) {
    accumulate_rays_avx512(rays, n, num_blocks, acc_re, acc_im);
  } else {
    accumulate_rays_avx2(rays, n, num_blocks, acc_re, acc_im);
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

  thread_local detail::ray_starts starts;
  thread_local std::vector<double> amplitude, phase0, step;
  const std::size_t n = rays.size();
  starts.resize(n);
  amplitude.resize(n), phase0.resize(n), step.resize(n);
  for (std::size_t pair = 0; pair < num_pairs; ++pair) {
    std::fill(acc_re.begin(), acc_re.end(), unaligned_lane_vector{});
    std::fill(acc_im.begin(), acc_im.end(), unaligned_lane_vector{});
    for (std::size_t r = 0; r < n; ++r) {
      const double d = rays.length_m(r)[pair];
      // Reduce the large start phase (~500 rad) in double before anything goes to float.
      phase0[r] = wrap(rays.phase_rad(r) + k_phase * f_first * d);
      step[r] = wrap(k_phase * numerology.subcarrier_spacing_hz * d);
      amplitude[r] = rays.amplitude(r)[pair];
      // Also keeps NaN (a broken path length) away from the float-to-int conversion in sin_cos.
      CSIPOS_CHECK(std::abs(phase0[r]) <= 4.0 && std::abs(step[r]) <= 4.0, "ray {}: phase {} / step {} not wrapped", r,
                   phase0[r], step[r]);
    }
    detail::start_rays(n, amplitude.data(), phase0.data(), step.data(), starts);
    detail::accumulate_rays(starts, n, num_blocks, acc_re.data(), acc_im.data());
    for (int i : used) {
      const int t = i - first;
      csi[static_cast<std::size_t>(i) * num_pairs + pair] =
          cf32(acc_re[t / lanes][t % lanes], acc_im[t / lanes][t % lanes]);
    }
  }
}

}  // namespace csipos::sim
