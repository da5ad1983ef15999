// SPDX-License-Identifier: MIT
#include "csipos/core/ofdm_numerology.h"
#include "csipos/core/units.h"
#include "csipos/dsp/complex_matrix.h"
#include "csipos/dsp/partial_dft_inverse.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace csipos::dsp {
namespace {

std::vector<long> tones_of(const ofdm_numerology& n) {
  std::vector<long> tones;
  for (int index : n.used_subcarriers) tones.push_back(subcarrier_number(index, n.num_subcarriers));
  return tones;
}

complex_matrix partial_dft(const std::vector<long>& tones, int w, int first_tap, int num_taps) {
  complex_matrix d(tones.size(), static_cast<std::size_t>(num_taps));
  for (std::size_t j = 0; j < tones.size(); ++j) {
    for (int k = 0; k < num_taps; ++k) {
      // The angle reduced modulo W first, so that it is exact (as the delay transform did).
      const long r = ((tones[j] * (first_tap + k)) % w + w) % w;
      d(j, static_cast<std::size_t>(k)) = std::polar(1.0, -two_pi * static_cast<double>(r) / w);
    }
  }
  return d;
}

double max_difference(const complex_matrix& a, const complex_matrix& b) {
  EXPECT_EQ(a.rows, b.rows);
  EXPECT_EQ(a.cols, b.cols);
  double m = 0;
  for (std::size_t i = 0; i < a.data.size(); ++i) m = std::max(m, std::abs(a.data[i] - b.data[i]));
  return m;
}

TEST(partial_dft_pseudo_inverse, equals_the_svd_pseudo_inverse_on_every_vht_grid) {
  for (double bandwidth : {20e6, 40e6, 80e6, 160e6}) {
    const auto n = vht_numerology(bandwidth);
    const auto tones = tones_of(n);
    for (int taps : {1, 8, 16, 32, 64, static_cast<int>(tones.size()) / 2, static_cast<int>(tones.size())}) {
      if (taps > static_cast<int>(tones.size())) continue;
      for (int first_tap : {0, -3, 5}) {
        SCOPED_TRACE(testing::Message() << bandwidth / 1e6 << " MHz, " << taps << " taps from " << first_tap);
        const auto d = partial_dft(tones, n.num_subcarriers, first_tap, taps);
        const auto closed = partial_dft_pseudo_inverse(tones, n.num_subcarriers, first_tap, taps);
        const auto svd = pseudo_inverse(d);
        // Entries are of order 1 / sqrt(W) or larger; 1e-11 is far below float32. Grids too
        // ill-conditioned for the closed form take the SVD itself: equal to the bit.
        EXPECT_LT(max_difference(closed, svd), 1e-11);
      }
    }
  }
}

TEST(partial_dft_pseudo_inverse, is_a_left_inverse_with_the_tones_in_any_order) {
  // A tone set of a captured grid (Intel 5300 style: every second tone) in a scrambled order.
  std::vector<long> tones;
  for (long s = -28; s <= 28; s += 2) tones.push_back(s);
  std::swap(tones[0], tones[7]);
  std::swap(tones[3], tones[20]);
  const int w = 64, taps = 12;
  const auto p = partial_dft_pseudo_inverse(tones, w, 0, taps);
  const auto identity = multiply(p, partial_dft(tones, w, 0, taps));
  for (int i = 0; i < taps; ++i) {
    for (int j = 0; j < taps; ++j) {
      EXPECT_NEAR(std::abs(identity(i, j) - cf64(i == j ? 1.0 : 0.0)), 0.0, 1e-12) << i << ", " << j;
    }
  }
}

TEST(partial_dft_pseudo_inverse, is_the_scaled_adjoint_on_the_full_grid) {
  std::vector<long> tones;
  for (long s = -8; s < 8; ++s) tones.push_back(s);
  const auto p = partial_dft_pseudo_inverse(tones, 16, 2, 5);
  const auto d = partial_dft(tones, 16, 2, 5);
  auto expected = adjoint(d);
  for (auto& x : expected.data) x /= 16.0;
  EXPECT_LT(max_difference(p, expected), 1e-15);
}

TEST(partial_dft_pseudo_inverse, refuses_repeated_tones_and_too_many_taps) {
  const std::vector<long> repeated{1, 2, 17};  // 17 = 1 modulo 16
  EXPECT_THROW(partial_dft_pseudo_inverse(repeated, 16, 0, 2), std::exception);
  const std::vector<long> few{1, 2, 3};
  EXPECT_THROW(partial_dft_pseudo_inverse(few, 16, 0, 4), std::exception);
}

}  // namespace
}  // namespace csipos::dsp
