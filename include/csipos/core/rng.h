// SPDX-License-Identifier: MIT
// Seeded random numbers with results that do not depend on the standard library: std::
// distributions are implementation-defined, so csipos draws its own from xoshiro256**.
// Parallel work derives one independent stream per item (derive_seed), which makes results
// independent of the thread count.
#pragma once

#include "csipos/core/complex.h"

#include <cstdint>
#include <limits>

namespace csipos {

/// SplitMix64 step: mixes a 64-bit state into a well-distributed value.
constexpr std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// Seed of the independent sub-stream `stream` of `seed` (e.g. one per sample or per AP).
constexpr std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t state = seed ^ (0xD1B54A32D192ED03ull * (stream + 1));
  splitmix64(state);
  return splitmix64(state);
}

/// xoshiro256** generator with uniform, normal and complex-normal draws.
/// Satisfies UniformRandomBitGenerator, so it also works with <algorithm> shuffles.
class rng {
 public:
  using result_type = std::uint64_t;

  explicit rng(std::uint64_t seed) {
    std::uint64_t state = seed;
    for (auto& word : s_) word = splitmix64(state);
  }

  static constexpr result_type min() { return 0; }
  static constexpr result_type max() { return std::numeric_limits<result_type>::max(); }

  result_type operator()() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  /// Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>((*this)() >> 11) * 0x1.0p-53; }
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Uniform integer in [0, n), n > 0 (Lemire's multiply-shift; bias < 2^-64 * n, negligible).
  std::uint64_t uniform_index(std::uint64_t n) {
    __extension__ using u128 = unsigned __int128;
    return static_cast<std::uint64_t>((static_cast<u128>((*this)()) * n) >> 64);
  }
  /// Standard normal N(0, 1) by the Marsaglia-Tsang ziggurat (128 layers): one 64-bit draw
  /// and a table look-up in 99 % of calls, so AWGN on thousands of tones per packet is cheap.
  /// The layer index and the value come from disjoint bits of the draw (the original
  /// algorithm's shared bits correlate them).
  double normal();
  /// Circularly-symmetric complex normal CN(0, variance).
  cf64 complex_normal(double variance = 1.0);

 private:
  static constexpr std::uint64_t rotl(std::uint64_t x, int k) {
    return (x << k) | (x >> (64 - k));
  }
  std::uint64_t s_[4];
};

}  // namespace csipos
