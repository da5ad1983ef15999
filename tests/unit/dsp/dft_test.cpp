// SPDX-License-Identifier: MIT
#include "csipos/core/rng.h"
#include "csipos/core/units.h"
#include "csipos/dsp/dft.h"

#include <gtest/gtest.h>

#include <cmath>
#include <thread>
#include <vector>

namespace csipos::dsp {
namespace {

// Single-precision FFT error grows like eps * log2(N) * |x|; 1e-4 relative to the RMS of the
// output is comfortably above that for N <= 512 and far below any indexing mistake.
constexpr double relative_tolerance = 1e-4;

std::vector<cf32> random_vector(std::size_t n, std::uint64_t seed) {
  rng r(seed);
  std::vector<cf32> v(n);
  for (auto& x : v) x = cf32(r.complex_normal());
  return v;
}

double rms(const std::vector<cf32>& v) {
  double s = 0.0;
  for (auto x : v) s += std::norm(x);
  return std::sqrt(s / static_cast<double>(v.size()));
}

struct dft_case {
  std::vector<std::size_t> dims;
  std::size_t batch;
  dft_direction direction;
};

class dft_matches_reference : public testing::TestWithParam<dft_case> {};

TEST_P(dft_matches_reference, fftw_equals_reference) {
  const auto& c = GetParam();
  std::size_t block = 1;
  for (auto d : c.dims) block *= d;
  const auto in = random_vector(block * c.batch, block);
  std::vector<cf32> expected(in.size()), actual(in.size());
  make_dft_reference()->transform(in, expected, c.dims, c.direction);
  make_dft_fftw()->transform(in, actual, c.dims, c.direction);
  const double scale = rms(expected);
  for (std::size_t i = 0; i < in.size(); ++i) {
    ASSERT_NEAR(std::abs(actual[i] - expected[i]) / scale, 0.0, relative_tolerance) << i;
  }
}

INSTANTIATE_TEST_SUITE_P(
    sizes_and_directions, dft_matches_reference,
    testing::Values(dft_case{{1}, 1, dft_direction::forward},
                    dft_case{{7}, 3, dft_direction::forward},
                    dft_case{{64}, 1, dft_direction::inverse},
                    dft_case{{256}, 4, dft_direction::forward},
                    dft_case{{256}, 2, dft_direction::inverse},
                    dft_case{{512}, 1, dft_direction::forward},
                    dft_case{{8, 128}, 2, dft_direction::forward},
                    dft_case{{8, 128}, 1, dft_direction::inverse},
                    dft_case{{3, 5}, 4, dft_direction::inverse}));

TEST(dft, reference_of_a_delta_is_a_complex_exponential) {
  // x[n] = delta[n - d]  ->  X[k] = exp(-j 2 pi k d / N).
  const std::size_t n = 16, d = 3;
  std::vector<cf32> x(n), big_x(n);
  x[d] = 1.0f;
  make_dft_reference()->transform_1d(x, big_x, n, dft_direction::forward);
  for (std::size_t k = 0; k < n; ++k) {
    const double angle = -two_pi * static_cast<double>(k * d) / static_cast<double>(n);
    EXPECT_NEAR(big_x[k].real(), std::cos(angle), 1e-6);
    EXPECT_NEAR(big_x[k].imag(), std::sin(angle), 1e-6);
  }
}

TEST(dft, inverse_of_forward_is_n_times_identity) {
  const std::size_t n = 256;
  const auto x = random_vector(n, 9);
  std::vector<cf32> y(n), z(n);
  auto fft = make_dft_fftw();
  fft->transform_1d(x, y, n, dft_direction::forward);
  fft->transform_1d(y, z, n, dft_direction::inverse);
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_NEAR(std::abs(z[i] / static_cast<float>(n) - x[i]), 0.0, 1e-5);
  }
}

TEST(dft, parseval_holds) {
  const std::size_t n = 128;
  const auto x = random_vector(n, 10);
  std::vector<cf32> y(n);
  make_dft_fftw()->transform_1d(x, y, n, dft_direction::forward);
  double ex = 0.0, ey = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    ex += std::norm(x[i]);
    ey += std::norm(y[i]);
  }
  EXPECT_NEAR(ey / static_cast<double>(n) / ex, 1.0, 1e-5);
}

TEST(dft, in_place_equals_out_of_place) {
  const std::size_t n = 256;
  const auto x = random_vector(n * 3, 11);
  auto fft = make_dft_fftw();
  std::vector<cf32> out(x.size()), in_place = x;
  fft->transform_1d(x, out, n, dft_direction::forward);
  fft->transform_1d(in_place, in_place, n, dft_direction::forward);
  // FFTW may pick different codelets in place, so equal up to rounding, not bit for bit.
  const double scale = rms(out);
  for (std::size_t i = 0; i < out.size(); ++i) {
    ASSERT_NEAR(std::abs(out[i] - in_place[i]) / scale, 0.0, relative_tolerance) << i;
  }
}

TEST(dft, concurrent_use_from_threads_gives_identical_results) {
  const std::size_t n = 256;
  const auto x = random_vector(n, 12);
  auto fft = make_dft_fftw();
  std::vector<cf32> expected(n);
  fft->transform_1d(x, expected, n, dft_direction::forward);
  std::vector<std::vector<cf32>> results(4, std::vector<cf32>(n));
  std::vector<std::thread> threads;
  for (auto& r : results) {
    threads.emplace_back([&] {
      // Different sizes force concurrent planning as well as concurrent execution.
      for (std::size_t m : {32u, 64u, 100u, 256u}) {
        std::vector<cf32> a(m), b(m);
        fft->transform_1d(a, b, m, dft_direction::inverse);
      }
      fft->transform_1d(x, r, n, dft_direction::forward);
    });
  }
  for (auto& t : threads) t.join();
  for (const auto& r : results) EXPECT_EQ(r, expected);
}

}  // namespace
}  // namespace csipos::dsp
