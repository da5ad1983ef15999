// SPDX-License-Identifier: MIT
#include "csipos/features/feature_vector.h"

#include "csipos/core/check.h"
#include "csipos/core/vector_clones.h"

#include <cmath>
#include <numbers>

namespace csipos::features {

namespace {

CSIPOS_VECTOR_CLONES double sum_of_squares(const float* v, std::size_t n) {
  // Eight partial sums: a single running sum is latency-bound (no reassociation without
  // -ffast-math) and the fixed split keeps the result deterministic.
  constexpr std::size_t ways = 8;
  double partial[ways] = {};
  std::size_t i = 0;
  for (; i + ways <= n; i += ways) {
    for (std::size_t k = 0; k < ways; ++k) partial[k] += static_cast<double>(v[i + k]) * v[i + k];
  }
  for (; i < n; ++i) partial[0] += static_cast<double>(v[i]) * v[i];
  double sum = 0.0;
  for (double p : partial) sum += p;
  return sum;
}

CSIPOS_VECTOR_CLONES void scale(float* v, std::size_t n, float factor) {
  for (std::size_t i = 0; i < n; ++i) v[i] *= factor;
}

}  // namespace

std::size_t compact_size(std::size_t num_blocks, int rows, int cols) {
  return num_blocks * static_cast<std::size_t>(rows * cols);
}

void stack_compact(std::span<const cf32> r, std::size_t num_blocks, int rows, int cols,
                   std::span<float> out) {
  const std::size_t n = static_cast<std::size_t>(rows * cols);
  CSIPOS_CHECK(rows % 2 == 0 && cols % 2 == 0);
  CSIPOS_CHECK_EQ(r.size(), num_blocks * n);
  CSIPOS_CHECK_EQ(out.size(), compact_size(num_blocks, rows, cols));
  const float root2 = std::numbers::sqrt2_v<float>;
  // Flat index of the conjugate partner of (a, b): (-a mod rows, -b mod cols).
  auto partner = [&](std::size_t f) {
    const std::size_t a = f / cols, b = f % cols;
    return ((rows - a) % rows) * cols + (cols - b) % cols;
  };
  // Real parts first (representatives and self-conjugate entries), then imaginary parts.
  std::size_t o = 0;
  for (std::size_t blk = 0; blk < num_blocks; ++blk) {
    for (std::size_t f = 0; f < n; ++f) {
      const std::size_t g = partner(f);
      if (f < g) out[o++] = root2 * r[blk * n + f].real();
      if (f == g) out[o++] = r[blk * n + f].real();
    }
  }
  for (std::size_t blk = 0; blk < num_blocks; ++blk) {
    for (std::size_t f = 0; f < n; ++f) {
      if (f < partner(f)) out[o++] = root2 * r[blk * n + f].imag();
    }
  }
  CSIPOS_CHECK_EQ(o, out.size());
}

bool normalise(std::span<float> v) {
  const double sum = sum_of_squares(v.data(), v.size());
  if (!(sum > 0.0) || !std::isfinite(sum)) return false;
  scale(v.data(), v.size(), static_cast<float>(1.0 / std::sqrt(sum)));
  return true;
}

}  // namespace csipos::features
