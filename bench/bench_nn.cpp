// SPDX-License-Identifier: MIT
// The probability-map network on LibTorch: training steps/s (batch 128, AdamW, BCE) and
// inference latency (batch 1) and throughput (batch 1024) through positioning_model::predict,
// F = 4096 features, K = 484 outputs, default widths. Same shapes as bench/peers/nn_peer.py.
#include "csipos/core/heap_policy.h"
#include "csipos/core/parallel.h"
#include "csipos/core/rng.h"
#include "csipos/dsp/gemm.h"
#include "csipos/nn/dense_network.h"
#include "csipos/nn/model.h"
#include "nn/torch_support_impl.h"

#include <benchmark/benchmark.h>

#include <immintrin.h>

#include <algorithm>
#include <chrono>
#include <cstring>

namespace csipos::nn {
namespace {

constexpr std::int64_t features = 4096, outputs = 484, batch = 128;

void bm_train_step(benchmark::State& state) {
  torch::set_num_threads(static_cast<int>(state.range(0)));
  torch::manual_seed(1);
  detail::network net(network_config{}, features, outputs);
  detail::glorot_initialise(net);
  torch::optim::AdamW opt(net.parameters(), torch::optim::AdamWOptions(1e-3));
  const auto x = torch::randn({batch * 8, features});
  const auto p = torch::softmax(torch::randn({batch * 8, outputs}), 1);
  net.train();
  std::int64_t i = 0;
  for (auto _ : state) {
    const auto xb = x.slice(0, (i % 8) * batch, (i % 8 + 1) * batch);
    const auto pb = p.slice(0, (i % 8) * batch, (i % 8 + 1) * batch);
    opt.zero_grad();
    auto loss = detail::bce_softmax_loss(net.forward(xb), pb);
    loss.backward();
    opt.step();
    benchmark::DoNotOptimize(loss.item<float>());
    ++i;
  }
  state.SetItemsProcessed(state.iterations() * batch);
}
BENCHMARK(bm_train_step)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

// Args: batch, input features (4096 full, 2048 compact), threads.
void bm_predict(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const auto f = static_cast<std::size_t>(state.range(1));
  torch::set_num_threads(static_cast<int>(state.range(2)));
  std::vector<double> grid(outputs * 2, 0.0);
  const positioning_model m(network_config{}, f, outputs, grid, 1);
  rng r(1);
  std::vector<float> x(n * f), out(n * outputs);
  for (auto& v : x) v = static_cast<float>(r.normal());
  for (auto _ : state) {
    m.predict(x, n, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * n));
}
BENCHMARK(bm_predict)
    ->Args({1, 4096, 2})->Args({1, 4096, 1})->Args({1, 2048, 2})->Args({1, 2048, 1})
    ->Args({1024, 4096, 2})->Args({1024, 2048, 2})
    ->UseRealTime()->Unit(benchmark::kMicrosecond);

// The folded inference form (nn/dense_network.h). Args: batch, input features, threads,
// precision (0: f32, 1: f16 weights).
void bm_dense_predict(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const auto f = static_cast<std::size_t>(state.range(1));
  const int threads = static_cast<int>(state.range(2));
  const auto precision = state.range(3) == 0 ? weight_precision::f32 : weight_precision::f16;
  std::vector<double> grid(outputs * 2, 0.0);
  const positioning_model m(network_config{}, f, outputs, grid, 1);
  const auto net = m.to_dense(precision);
  rng r(1);
  std::vector<float> x(n * f), out(n * outputs);
  for (auto& v : x) v = static_cast<float>(r.normal());
  for (auto _ : state) {
    net.forward(x, n, out, threads);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * n));
  state.counters["weight_MB"] = static_cast<double>(net.weight_bytes()) / 1e6;
}
BENCHMARK(bm_dense_predict)
    ->Args({1, 4096, 2, 0})->Args({1, 4096, 2, 1})->Args({1, 4096, 1, 0})->Args({1, 4096, 1, 1})
    ->Args({1, 2048, 2, 0})->Args({1, 2048, 2, 1})
    ->Args({1, 2048, 1, 1})->Args({1024, 2048, 2, 0})
    ->UseRealTime()->Unit(benchmark::kMicrosecond);
// The live agent's regime (apps/csipos/agent.cpp): the packets that queued while the last batch
// ran, a few at a time, on one thread, 1024 compact features.
BENCHMARK(bm_dense_predict)
    ->ArgsProduct({{1, 2, 4, 8, 16}, {1024}, {1}, {0, 1}})
    ->UseRealTime()->Unit(benchmark::kMicrosecond);

// Sum of n floats with eight independent vector sums, so the loop is bound by the loads and not by
// the latency of one addition chain, in the widest vectors the CPU has (what OpenBLAS's sgemv
// and the f16 kernel load with): AVX-512, AVX2, or the SSE2 every x86-64 has.
__attribute__((target("avx512f"))) float sum_avx512(const float* p, std::size_t n) {
  __m512 acc[8];
  for (auto& v : acc) v = _mm512_setzero_ps();
  for (std::size_t i = 0; i + 128 <= n; i += 128) {
    for (int l = 0; l < 8; ++l) acc[l] = _mm512_add_ps(acc[l], _mm512_loadu_ps(p + i + 16 * l));
  }
  for (int l = 1; l < 8; ++l) acc[0] = _mm512_add_ps(acc[0], acc[l]);
  return _mm512_reduce_add_ps(acc[0]);
}
__attribute__((target("avx2"))) float sum_avx2(const float* p, std::size_t n) {
  __m256 acc[8];
  for (auto& v : acc) v = _mm256_setzero_ps();
  for (std::size_t i = 0; i + 64 <= n; i += 64) {
    for (int l = 0; l < 8; ++l) acc[l] = _mm256_add_ps(acc[l], _mm256_loadu_ps(p + i + 8 * l));
  }
  for (int l = 1; l < 8; ++l) acc[0] = _mm256_add_ps(acc[0], acc[l]);
  alignas(32) float lanes[8];
  _mm256_store_ps(lanes, acc[0]);
  return lanes[0] + lanes[1] + lanes[2] + lanes[3] + lanes[4] + lanes[5] + lanes[6] + lanes[7];
}
float sum_sse2(const float* p, std::size_t n) {
  __m128 acc[8];
  for (auto& v : acc) v = _mm_setzero_ps();
  for (std::size_t i = 0; i + 32 <= n; i += 32) {
    for (int l = 0; l < 8; ++l) acc[l] = _mm_add_ps(acc[l], _mm_loadu_ps(p + i + 4 * l));
  }
  for (int l = 1; l < 8; ++l) acc[0] = _mm_add_ps(acc[0], acc[l]);
  alignas(16) float lanes[4];
  _mm_store_ps(lanes, acc[0]);
  return lanes[0] + lanes[1] + lanes[2] + lanes[3];
}

float (*fastest_sum())(const float*, std::size_t) {
  return __builtin_cpu_supports("avx512f") ? sum_avx512 : __builtin_cpu_supports("avx2") ? sum_avx2 : sum_sse2;
}

// Batch 1 with the weights out of every cache: before each timed pass the benchmark reads a
// 256 MiB buffer on each of the pass's threads, so the pass reads its weights from DRAM, as a
// locator that ran something else between two packets would. Measured on a VM whose CPU reports
// a 480 MiB L3: a 64 MB buffer left part of the weights cached (cold 514 against warm 414 us);
// 256 MiB is read at half the rate of 21 MiB (25 against 52 GB/s), so it is not held in the
// cache this VM gets, and the cold pass (787 us) sits at the DRAM rate's 850 us. Args: input features, threads, precision. Manual time: the pass only.
void bm_dense_predict_cold(benchmark::State& state) {
  const auto f = static_cast<std::size_t>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  const auto precision = state.range(2) == 0 ? weight_precision::f32 : weight_precision::f16;
  std::vector<double> grid(outputs * 2, 0.0);
  const positioning_model m(network_config{}, f, outputs, grid, 1);
  const auto net = m.to_dense(precision);
  rng r(1);
  std::vector<float> x(f), out(outputs);
  for (auto& v : x) v = static_cast<float>(r.normal());
  std::vector<float> evict((256u << 20) / sizeof(float), 1.0f);
  benchmark::DoNotOptimize(evict.data());
  auto* sum = fastest_sum();
  std::vector<float> sums(static_cast<std::size_t>(threads) * 16);
  const std::size_t slice = evict.size() / static_cast<std::size_t>(threads);
  for (auto _ : state) {
    // Every thread that runs the pass reads its share of the 256 MiB (reads only: written lines
    // would be written back during the timed pass), so each core's caches lose the weights. On
    // the OpenMP pool the pass itself runs on (OpenBLAS's and the f16 kernel's), as the peer's
    // eviction runs on PyTorch's: both passes then start with awake threads.
#pragma omp parallel for num_threads(threads) schedule(static)
    for (int t = 0; t < threads; ++t) {
      sums[static_cast<std::size_t>(t) * 16] = sum(evict.data() + static_cast<std::size_t>(t) * slice, slice);
    }
    benchmark::DoNotOptimize(sums.data());
    benchmark::ClobberMemory();
    const auto start = std::chrono::steady_clock::now();
    net.forward(x, 1, out, threads);
    benchmark::DoNotOptimize(out.data());
    state.SetIterationTime(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  state.counters["weight_MB"] = static_cast<double>(net.weight_bytes()) / 1e6;
}
// 300 passes: each pays an untimed eviction (10-20 ms).
BENCHMARK(bm_dense_predict_cold)->Args({4096, 2, 0})->Args({4096, 2, 1})->Args({4096, 1, 0})->Args({4096, 1, 1})
    ->Iterations(300)->UseManualTime()->Unit(benchmark::kMicrosecond);

// The physical limit of a batch-1 pass: reading the weights. range(0) MiB summed by range(1)
// threads, again and again, so the buffer stays wherever its size lets it (about the weights'
// 10.6 or 21.2 MB, one network's; 17 and 33 MiB, the deployed chain's four: the caches if they
// fit; 256 MiB: DRAM). Reports GB/s read.
void bm_read_rate(benchmark::State& state) {
  const std::size_t bytes = static_cast<std::size_t>(state.range(0)) << 20;
  const int threads = static_cast<int>(state.range(1));
  std::vector<float> a(bytes / sizeof(float), 1.0f);
  const std::size_t per = a.size() / static_cast<std::size_t>(threads);
  auto* sum = fastest_sum();
  std::vector<float> sums(static_cast<std::size_t>(threads) * 16);
  // Each thread reads its own half 16 times per start, so the threads' start-up is not charged to
  // the bandwidth (the network's passes run on thread pools that already exist).
  constexpr int passes = 16;
  for (auto _ : state) {
    parallel_for(static_cast<std::size_t>(threads), threads, [&](std::size_t t) {
      for (int r = 0; r < passes; ++r) sums[t * 16] += sum(a.data() + t * per, per);
    });
    benchmark::DoNotOptimize(sums.data());
  }
  state.counters["GB/s"] = benchmark::Counter(static_cast<double>(bytes) * passes * static_cast<double>(state.iterations()) / 1e9,
                                              benchmark::Counter::kIsRate);
}
// 17 and 33 MiB: the four networks of the deployed chain (bench/run_locate_bench.sh), f16 and f32.
BENCHMARK(bm_read_rate)->ArgsProduct({{11, 17, 21, 33, 256}, {2, 1}})
    ->Repetitions(5)->UseRealTime()->Unit(benchmark::kMillisecond);

// The limit of a batched pass: its FLOPs at the sgemm rate on the widest layer's shape (a
// batch of 1,024 times a 1,024 x 1,024 weight, as dense_network runs it), on 1 or 2 BLAS threads.
void bm_sgemm_rate(benchmark::State& state) {
  const std::size_t m = 1024, n = 1024, k = 1024;
  std::vector<float> a(m * k, 0.5f), b(n * k, 0.25f), c(m * n);
  const dsp::blas_thread_scope blas_threads(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    dsp::gemm_f32_bt(m, n, k, a, b, c);
    benchmark::DoNotOptimize(c.data());
  }
  state.counters["GFLOP/s"] = benchmark::Counter(2.0 * m * n * k * static_cast<double>(state.iterations()) / 1e9,
                                                 benchmark::Counter::kIsRate);
}
BENCHMARK(bm_sgemm_rate)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace csipos::nn

int main(int argc, char** argv) {
  csipos::use_reusable_heap();  // the CLI's allocator policy (core/heap_policy.h)
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
