// SPDX-License-Identifier: MIT
// Feature extraction kernels: AP-samples/s for MR = 4, MT = 2, W = 256, C = 64 for each feature
// type on 1 and 2 threads, and the machine's cgemm rate on the LS transform's own shape (the
// roofline denominator: FLOPs per sample / cgemm FLOP/s).
#include "csipos/core/rng.h"
#include "csipos/dsp/gemm.h"
#include "csipos/features/extractor.h"

#include <benchmark/benchmark.h>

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
BENCHMARK(bm_cgemm_rate)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace csipos::features

BENCHMARK_MAIN();
