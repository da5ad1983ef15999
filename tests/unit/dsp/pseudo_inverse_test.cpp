// SPDX-License-Identifier: MIT
#include "csipos/core/rng.h"
#include "csipos/dsp/complex_matrix.h"

#include <gtest/gtest.h>

namespace csipos::dsp {
namespace {

complex_matrix random_matrix(std::size_t rows, std::size_t cols, std::uint64_t seed) {
  rng r(seed);
  complex_matrix m(rows, cols);
  for (auto& x : m.data) x = r.complex_normal();
  return m;
}

TEST(pseudo_inverse, left_inverse_of_a_tall_full_rank_matrix) {
  const auto a = random_matrix(40, 7, 1);
  const auto p = pseudo_inverse(a);
  ASSERT_EQ(p.rows, 7u);
  ASSERT_EQ(p.cols, 40u);
  const auto identity = multiply(p, a);
  for (std::size_t i = 0; i < 7; ++i) {
    for (std::size_t j = 0; j < 7; ++j) {
      EXPECT_NEAR(std::abs(identity(i, j) - cf64(i == j ? 1.0 : 0.0)), 0.0, 1e-12);
    }
  }
}

TEST(pseudo_inverse, satisfies_the_penrose_conditions_for_a_rank_deficient_matrix) {
  // a = u * v with inner dimension 2 has rank 2.
  const auto a = multiply(random_matrix(6, 2, 2), random_matrix(2, 5, 3));
  const auto p = pseudo_inverse(a, 1e-10);
  const auto apa = multiply(multiply(a, p), a);
  const auto pap = multiply(multiply(p, a), p);
  for (std::size_t i = 0; i < a.data.size(); ++i) EXPECT_NEAR(std::abs(apa.data[i] - a.data[i]), 0, 1e-10);
  for (std::size_t i = 0; i < p.data.size(); ++i) EXPECT_NEAR(std::abs(pap.data[i] - p.data[i]), 0, 1e-10);
  // A P and P A are Hermitian.
  const auto ap = multiply(a, p);
  const auto ap_h = adjoint(ap);
  for (std::size_t i = 0; i < ap.data.size(); ++i) EXPECT_NEAR(std::abs(ap.data[i] - ap_h.data[i]), 0, 1e-10);
}

}  // namespace
}  // namespace csipos::dsp
