// SPDX-License-Identifier: MIT
#include "csipos/core/half.h"
#include "csipos/core/rng.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace csipos {
namespace {

TEST(half, every_half_round_trips_through_float) {
  for (std::uint32_t bits = 0; bits < 0x10000u; ++bits) {
    const auto h = static_cast<std::uint16_t>(bits);
    const float f = half_bits_to_float(h);
    if (std::isnan(f)) {
      EXPECT_TRUE(std::isnan(half_bits_to_float(float_to_half_bits(f)))) << bits;
    } else {
      EXPECT_EQ(float_to_half_bits(f), h) << bits;
    }
  }
}

TEST(half, known_values) {
  EXPECT_EQ(float_to_half_bits(1.0f), 0x3c00);
  EXPECT_EQ(float_to_half_bits(-2.0f), 0xc000);
  EXPECT_EQ(float_to_half_bits(65504.0f), 0x7bff);          // largest finite half
  EXPECT_EQ(float_to_half_bits(65520.0f), 0x7c00);          // halfway to 2^16: ties to even = inf
  EXPECT_EQ(float_to_half_bits(0x1p-24f), 0x0001);          // smallest subnormal
  EXPECT_EQ(float_to_half_bits(0x1p-25f), 0x0000);          // halfway to it: ties to even = 0
  EXPECT_EQ(float_to_half_bits(0x1.8p-25f), 0x0001);
  EXPECT_EQ(float_to_half_bits(std::numeric_limits<float>::infinity()), 0x7c00);
  EXPECT_EQ(half_bits_to_float(0x3555), 0x1.554p-2f);       // 1/3 rounded
  EXPECT_EQ(float_to_half_bits(1.0f + 0x1p-11f), 0x3c00);   // tie, even mantissa stays
  EXPECT_EQ(float_to_half_bits(1.0f + 3 * 0x1p-11f), 0x3c02);  // tie, odd mantissa rounds up
}

TEST(half, rounding_is_to_the_nearest_half) {
  // For random floats across the half range, no neighbouring half is nearer than the result.
  rng r(7);
  for (int i = 0; i < 200000; ++i) {
    const float f = static_cast<float>(r.normal() * std::exp2(r.uniform() * 30.0 - 20.0));
    const std::uint16_t h = float_to_half_bits(f);
    const double err = std::abs(static_cast<double>(half_bits_to_float(h)) - f);
    for (const int step : {-1, 1}) {
      const auto n = static_cast<std::uint16_t>(h + step);
      const float g = half_bits_to_float(n);
      if (std::isnan(g) || std::isinf(g) || (n ^ h) & 0x8000) continue;
      EXPECT_LE(err, std::abs(static_cast<double>(g) - f)) << f;
    }
  }
}

}  // namespace
}  // namespace csipos
