// SPDX-License-Identifier: MIT
// Feature extraction kernels: AP-samples/s for MR = 4, MT = 2, W = 256, C = 64 for each feature
// type on 1 and 2 threads, and the machine's rates for the limit of each type, measured on the
// kernels' own shapes in the same run: cgemm on the LS transform's shape, FFTW on the
// autocorrelation's 8 x 128 2-D and the 256-point 1-D transforms (GFLOP/s at 5 N log2 N), and a
// STREAM-like copy (GB/s, read + write) on 1 and 2 threads.
#include "csipos/core/rng.h"
#include "csipos/core/heap_policy.h"
#include "csipos/core/parallel.h"
#include "csipos/dsp/dft.h"
#include "csipos/dsp/gemm.h"
#include "csipos/features/extractor.h"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace csipos::features {
namespace {

constexpr std::size_t batch = 1024;

std::vector<cf32> random_csi(const ofdm_numerology& n, std::size_t count) {
  rng r(1);
  std::vector<cf32> csi(count * 256 * 8);
  for (std::size_t b = 0; b < count; ++b)
    for (int i : n.used_subcarriers)
      for (int p = 0; p < 8; ++p) csi[(b * 256 + i) * 8 + p] = cf32(r.complex_normal());
  return csi;
}

void bm_extract(benchmark::State& state, feature_type type, delay_method delay) {
  const auto n = vht_numerology(80e6);
  const auto csi = random_csi(n, batch);
  const int threads = static_cast<int>(state.range(0));
  const feature_extractor x({.type = type, .delay = delay}, n, 4, 2, threads);
  std::vector<float> f(batch * x.num_features());
  std::vector<std::uint8_t> valid(batch);
  for (auto _ : state) {
    x.extract(csi, batch, f, valid);
    benchmark::DoNotOptimize(f.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * batch));
}
BENCHMARK_CAPTURE(bm_extract, autocorr_ls, feature_type::autocorr, delay_method::ls)
    ->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(bm_extract, autocorr_ifft, feature_type::autocorr, delay_method::ifft)
    ->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(bm_extract, autocorr_freq, feature_type::autocorr_freq, delay_method::ls)
    ->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(bm_extract, beamspace_ls, feature_type::beamspace, delay_method::ls)
    ->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

// cgemm of the LS transform's shape for a large batch, on 1 or 2 BLAS threads: [M x 242] times
// [242 x 64] with M = 8 x 1024 rows. Reports FLOP/s (8 real FLOPs per complex multiply-add).
void bm_cgemm_rate(benchmark::State& state) {
  const std::size_t m = 8 * batch, k = 242, nn = 64;
  std::vector<cf32> a(m * k, cf32(0.5f, -0.25f)), b(nn * k, cf32(0.1f, 0.3f)), c(m * nn);
  const dsp::blas_thread_scope blas_threads(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    dsp::gemm_cf32(m, nn, k, a, b, true, c);
    benchmark::DoNotOptimize(c.data());
  }
  state.counters["GFLOP/s"] = benchmark::Counter(
      8.0 * m * nn * k * static_cast<double>(state.iterations()) / 1e9, benchmark::Counter::kIsRate);
}
// A limit uses the best rate the machine reached, not a typical one: the "max" aggregate.
double best_of(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }

BENCHMARK(bm_cgemm_rate)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond)->ComputeStatistics("max", best_of);

// FFTW on `rows` x `cols` transforms (rows = 1: 1-D) as the extractor runs them: each thread
// transforms its own few arrays, which stay in its cache, 256 times per iteration, forward and
// inverse in turn, in place. Reports GFLOP/s by the 5 N log2 N convention. (Out of place, FFTW's
// plans for these shapes add a copy and measured half the rate: the limit would have been
// below what the extractor reaches.)
void bm_fft_rate(benchmark::State& state) {
  const auto rows = static_cast<std::size_t>(state.range(0)), cols = static_cast<std::size_t>(state.range(1));
  const int threads = static_cast<int>(state.range(2));
  const std::size_t n = rows * cols, per_thread = static_cast<std::size_t>(state.range(3)), reps = 256;
  const auto fft = dsp::make_dft_fftw();
  const std::size_t dims2[2] = {rows, cols}, dims1[1] = {cols};
  const std::span<const std::size_t> dims = rows > 1 ? std::span<const std::size_t>(dims2) : std::span<const std::size_t>(dims1);
  // In place, as the extractor transforms, on zeros: FFTW's arithmetic does not depend on the
  // values, and zeros neither grow nor turn subnormal over 256 unnormalised transforms.
  std::vector<std::vector<cf32>> data(static_cast<std::size_t>(threads), std::vector<cf32>(per_thread * n));
  for (auto& d : data) {  // both plans made before timing
    fft->transform(d, d, dims, dsp::dft_direction::forward);
    fft->transform(d, d, dims, dsp::dft_direction::inverse);
  }
  for (auto _ : state) {
    parallel_for(static_cast<std::size_t>(threads), threads, [&](std::size_t t) {
      for (std::size_t r = 0; r < reps; ++r) {
        fft->transform(data[t], data[t], dims, r % 2 ? dsp::dft_direction::inverse : dsp::dft_direction::forward);
      }
    });
    benchmark::DoNotOptimize(data.data());
  }
  const double flops = 5.0 * static_cast<double>(n) * std::log2(static_cast<double>(n)) *
                       static_cast<double>(per_thread * reps * static_cast<std::size_t>(threads));
  state.counters["GFLOP/s"] = benchmark::Counter(flops * static_cast<double>(state.iterations()) / 1e9, benchmark::Counter::kIsRate);
}
// Args: rows (1: a 1-D transform), length, threads, arrays per call. The autocorrelation's shapes
// (features/autocorrelation.h): 8 delay rows of 128 points, 256 antenna columns of 8 points and
// one 8 x 128 array per call; autocorr-freq's and the IFFT transform's 256-point rows.
BENCHMARK(bm_fft_rate)->Args({8, 128, 1, 4})->Args({8, 128, 2, 1})->Args({1, 256, 1, 4})->Args({1, 256, 2, 4})
    ->Args({1, 128, 2, 8})->Args({1, 8, 2, 256})
    ->UseRealTime()->Unit(benchmark::kMillisecond)->ComputeStatistics("max", best_of);

// Memory bandwidth: a 256 MB copy (read + write counted), split over range(0) threads.
void bm_stream_copy(benchmark::State& state) {
  const std::size_t bytes = 256u << 20;
  const int threads = static_cast<int>(state.range(0));
  std::vector<char> a(bytes, 1), b(bytes, 0);
  const std::size_t per = bytes / static_cast<std::size_t>(threads);
  for (auto _ : state) {
    parallel_for(static_cast<std::size_t>(threads), threads, [&](std::size_t t) { std::memcpy(b.data() + t * per, a.data() + t * per, per); });
    benchmark::DoNotOptimize(b.data());
  }
  state.counters["GB/s"] = benchmark::Counter(2.0 * bytes * static_cast<double>(state.iterations()) / 1e9,
                                              benchmark::Counter::kIsRate);
}
BENCHMARK(bm_stream_copy)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond)->ComputeStatistics("max", best_of);

}  // namespace
}  // namespace csipos::features

int main(int argc, char** argv) {
  csipos::use_reusable_heap();  // the CLI's allocator policy (core/heap_policy.h), as the peers get
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
