// SPDX-License-Identifier: MIT
// The probability-map network on LibTorch: training steps/s (batch 128, AdamW, BCE) and
// inference latency (batch 1) and throughput (batch 1024) through positioning_model::predict,
// F = 4096 features, K = 484 outputs, default widths. Same shapes as bench/peers/nn_peer.py.
#include "csipos/core/heap_policy.h"
#include "csipos/core/rng.h"
#include "csipos/nn/dense_network.h"
#include "csipos/nn/model.h"
#include "nn/torch_support_impl.h"

#include <benchmark/benchmark.h>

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
    ->Args({1, 4096, 2, 0})->Args({1, 4096, 2, 1})->Args({1, 2048, 2, 0})->Args({1, 2048, 2, 1})
    ->Args({1, 2048, 1, 1})->Args({1024, 2048, 2, 0})
    ->UseRealTime()->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace csipos::nn

int main(int argc, char** argv) {
  csipos::use_reusable_heap();  // the CLI's allocator policy (core/heap_policy.h)
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
