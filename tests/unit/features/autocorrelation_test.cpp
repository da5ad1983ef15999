// SPDX-License-Identifier: MIT
#include "csipos/core/ofdm_numerology.h"
#include "csipos/core/rng.h"
#include "csipos/dsp/dft.h"
#include "csipos/features/autocorrelation.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <tuple>

namespace csipos::features {
namespace {

// FFT in float against a double direct sum: error ~ eps * log(N) * |R|max.
constexpr double relative_tolerance = 2e-5;

// A float's IEEE bits: equal bits are equal values, +0 and -0 told apart.
std::uint32_t bits(float x) { return std::bit_cast<std::uint32_t>(x); }

std::vector<cf32> random_taps(int mr, int c, std::uint64_t seed) {
  rng r(seed);
  std::vector<cf32> t(static_cast<std::size_t>(mr * c));
  for (auto& x : t) x = cf32(r.complex_normal());
  return t;
}

double max_abs(const std::vector<cf32>& v) {
  double m = 0;
  for (auto x : v) m = std::max(m, double(std::abs(x)));
  return m;
}

class autocorrelation_sizes : public testing::TestWithParam<std::tuple<int, int>> {};

TEST_P(autocorrelation_sizes, fft_equals_the_direct_sum) {
  const auto [mr, c] = GetParam();
  const auto taps = random_taps(mr, c, 100 * mr + c);
  const autocorrelation_fft fft(1, mr, c);
  std::vector<cf32> direct(4 * mr * c), fast(4 * mr * c), work(fft.work_size());
  autocorrelation_direct(taps, mr, c, direct);
  fft(taps, *dsp::make_dft_fftw(), fast, work);
  const double scale = max_abs(direct);
  for (std::size_t i = 0; i < direct.size(); ++i) {
    ASSERT_NEAR(std::abs(fast[i] - direct[i]) / scale, 0.0, relative_tolerance) << i;
  }
}

TEST_P(autocorrelation_sizes, is_hermitian) {
  const auto [mr, c] = GetParam();
  const auto taps = random_taps(mr, c, 7);
  const autocorrelation_fft fft(1, mr, c);
  std::vector<cf32> r(4 * mr * c), work(fft.work_size());
  fft(taps, *dsp::make_dft_fftw(), r, work);
  const int rows = 2 * mr, cols = 2 * c;
  const double scale = max_abs(r);
  for (int a = 0; a < rows; ++a) {
    for (int b = 0; b < cols; ++b) {
      const cf32 x = r[a * cols + b], y = r[((rows - a) % rows) * cols + (cols - b) % cols];
      ASSERT_NEAR(std::abs(x - std::conj(y)) / scale, 0.0, relative_tolerance);
    }
  }
  // Zero lag is the total energy.
  double energy = 0;
  for (auto t : taps) energy += std::norm(t);
  EXPECT_NEAR(r[0].real(), energy, 1e-4 * energy);
}

TEST_P(autocorrelation_sizes, every_tx_antenna_equals_its_own_direct_sum) {
  // Each TX antenna's lags from the one batch of every antenna's rows.
  const auto [mr, c] = GetParam();
  const auto dft = dsp::make_dft_fftw();
  for (int mt : {2, 3, 4}) {
    const auto taps = random_taps(mt * mr, c, 31 * mt + mr);
    const autocorrelation_fft fft(mt, mr, c);
    const std::size_t lags = 4 * static_cast<std::size_t>(mr * c);
    std::vector<cf32> all(mt * lags), work(fft.work_size());
    fft(taps, *dft, all, work);
    for (int m = 0; m < mt; ++m) {
      const std::vector<cf32> own(taps.begin() + m * mr * c, taps.begin() + (m + 1) * mr * c);
      std::vector<cf32> direct(lags);
      autocorrelation_direct(own, mr, c, direct);
      const double scale = max_abs(direct);
      for (std::size_t i = 0; i < lags; ++i) {
        ASSERT_NEAR(std::abs(all[m * lags + i] - direct[i]) / scale, 0.0, relative_tolerance)
            << "MT " << mt << ", antenna " << m << ", lag " << i;
      }
    }
  }
}

TEST_P(autocorrelation_sizes, split_lags_are_the_complex_lags_bit_for_bit_at_any_stride) {
  const auto [mr, c] = GetParam();
  const auto dft = dsp::make_dft_fftw();
  for (int mt : {1, 2, 3}) {
    const auto taps = random_taps(mt * mr, c, 11 * mt + mr);
    const autocorrelation_fft fft(mt, mr, c);
    const std::size_t lags = 4 * static_cast<std::size_t>(mr * c);
    std::vector<cf32> complex_lags(mt * lags), work(fft.work_size());
    fft(taps, *dft, complex_lags, work);
    // The two layouts the extractor writes: the AP's [Re; Im] (stride lags) and per TX (2 lags).
    for (const std::size_t stride : {lags, 2 * lags}) {
      std::vector<float> v(2 * mt * lags, -1.0f);
      const std::span<float> im = std::span<float>(v).subspan(stride == lags ? mt * lags : lags);
      fft(taps, *dft, autocorrelation_fft::split_lags{v, im, stride}, work);
      for (std::size_t m = 0; m < static_cast<std::size_t>(mt); ++m) {
        for (std::size_t i = 0; i < lags; ++i) {
          ASSERT_EQ(bits(v[m * stride + i]), bits(complex_lags[m * lags + i].real())) << "MT " << mt << ", stride " << stride;
          ASSERT_EQ(bits(im[m * stride + i]), bits(complex_lags[m * lags + i].imag())) << "MT " << mt << ", stride " << stride;
        }
      }
    }
  }
}

TEST(autocorrelation_fft, reused_work_leaves_no_trace_for_one_or_three_tx_antennas) {
  const int mr = 4, c = 16;
  const auto dft = dsp::make_dft_fftw();
  for (int mt : {1, 3}) {
    const autocorrelation_fft fft(mt, mr, c);
    std::vector<cf32> work(fft.work_size(), cf32(0.0f)), fresh(fft.work_size(), cf32(0.0f));
    std::vector<cf32> out(mt * 4 * mr * c), expected(out.size());
    for (int packet = 0; packet < 40; ++packet) fft(random_taps(mt * mr, c, 900 + packet), *dft, out, work);
    const auto taps = random_taps(mt * mr, c, 77);
    fft(taps, *dft, out, work);
    fft(taps, *dft, expected, fresh);
    EXPECT_EQ(out, expected) << "MT " << mt;
  }
}

TEST(autocorrelation_fft, an_antenna_is_unaffected_by_a_much_stronger_partner) {
  // Antenna 1 is 1e3 x antenna 0 (60 dB) and shares its batch of transforms: antenna 0's lags
  // keep the precision of its own scale (an implementation that mixed them would not).
  const int mr = 4, c = 16;
  auto taps = random_taps(2 * mr, c, 5);
  for (int i = mr * c; i < 2 * mr * c; ++i) taps[static_cast<std::size_t>(i)] *= 1e3f;
  const autocorrelation_fft fft(2, mr, c);
  std::vector<cf32> all(2 * 4 * mr * c), work(fft.work_size()), direct(4 * mr * c);
  fft(taps, *dsp::make_dft_fftw(), all, work);
  autocorrelation_direct(std::vector<cf32>(taps.begin(), taps.begin() + mr * c), mr, c, direct);
  const double scale = max_abs(direct);
  double worst = 0;
  for (std::size_t i = 0; i < direct.size(); ++i) worst = std::max(worst, double(std::abs(all[i] - direct[i])) / scale);
  EXPECT_LT(worst, relative_tolerance);
}

// The frequency-domain variant against its definition, in double: R[kappa, tau] =
// sum over trained tones s and antennas n of h[s, n] conj(h[s, n + kappa]) e^{+j 2 pi s tau / W},
// at row kappa mod 2MR (row MR, lag -MR, is 0) and column tau mod 2C, tau = -C..C-1 - negative
// lags included (the kernel derives them from the positive ones by symmetry).
// The last parameter: the HE grid (4x the tones, up to W = 2048) instead of VHT's.
class autocorrelation_frequency_sizes : public testing::TestWithParam<std::tuple<int, int, int, double, bool>> {};

TEST_P(autocorrelation_frequency_sizes, equals_its_definition_for_every_tx_antenna) {
  const auto [mr, mt, c, bandwidth_hz, he] = GetParam();
  const auto numerology = he ? he_numerology(bandwidth_hz) : vht_numerology(bandwidth_hz);
  const int w = numerology.num_subcarriers, rows = 2 * mr, cols = 2 * c;
  rng r(static_cast<std::uint64_t>(10 * mr + mt + c));
  // Every tone random, the untrained ones too: the kernel must read the trained tones only.
  std::vector<cf32> csi(static_cast<std::size_t>(w * mr * mt));
  for (auto& x : csi) x = cf32(r.complex_normal());
  const auto dft = dsp::make_dft_fftw();
  std::vector<cf32> work(autocorrelation_frequency_work_size(mr, static_cast<std::size_t>(w)), cf32(7.0f));  // stale work
  for (int tx = 0; tx < mt; ++tx) {
    std::vector<cf32> got(static_cast<std::size_t>(rows * cols)), want(got.size());
    autocorrelation_frequency(csi, numerology, mr, mt, tx, c, *dft, got, work);
    for (int kappa = -(mr - 1); kappa < mr; ++kappa) {
      for (int tau = -c; tau < c; ++tau) {
        cf64 sum = 0.0;
        for (int i : numerology.used_subcarriers) {
          const double s = subcarrier_number(i, w);
          cf64 q = 0.0;
          for (int n = std::max(0, -kappa); n < std::min(mr, mr - kappa); ++n) {
            q += cf64(csi[static_cast<std::size_t>((i * mr + n) * mt + tx)]) * std::conj(cf64(csi[static_cast<std::size_t>((i * mr + n + kappa) * mt + tx)]));
          }
          sum += q * std::polar(1.0, 2 * std::numbers::pi * s * tau / w);
        }
        want[static_cast<std::size_t>(((kappa + rows) % rows) * cols + (tau + cols) % cols)] = cf32(sum);
      }
    }
    const double scale = max_abs(want);
    for (std::size_t i = 0; i < want.size(); ++i) {
      ASSERT_LT(std::abs(cf64(got[i]) - cf64(want[i])) / scale, relative_tolerance)
          << "TX " << tx << ", row " << i / static_cast<std::size_t>(cols) << ", column " << i % static_cast<std::size_t>(cols);
    }
    // Apart, the same values bit for bit.
    std::vector<float> re(got.size(), -1.0f), im(got.size(), -1.0f);
    autocorrelation_frequency(csi, numerology, mr, mt, tx, c, *dft, re, im, work);
    for (std::size_t i = 0; i < got.size(); ++i) {
      ASSERT_EQ(bits(re[i]), bits(got[i].real())) << "TX " << tx << ", value " << i;
      ASSERT_EQ(bits(im[i]), bits(got[i].imag())) << "TX " << tx << ", value " << i;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(antennas_taps_and_bandwidths, autocorrelation_frequency_sizes,
                         testing::Values(std::tuple{4, 2, 64, 80e6, false}, std::tuple{3, 1, 16, 20e6, false},
                                         std::tuple{1, 3, 8, 40e6, false}, std::tuple{8, 2, 32, 160e6, false},
                                         std::tuple{2, 1, 16, 20e6, true}, std::tuple{2, 2, 64, 80e6, true},
                                         std::tuple{2, 1, 128, 160e6, true}));

INSTANTIATE_TEST_SUITE_P(antennas_and_taps, autocorrelation_sizes,
                         testing::Values(std::tuple{1, 1}, std::tuple{1, 16}, std::tuple{2, 8},
                                         std::tuple{3, 5}, std::tuple{4, 64}, std::tuple{8, 16}));

}  // namespace
}  // namespace csipos::features
