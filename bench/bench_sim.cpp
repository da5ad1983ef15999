// SPDX-License-Identifier: MIT
// Simulator kernels on the lab-los preset (4 x 2 link, W = 256): geometry (rays), frequency
// response synthesis, and a whole impaired packet. Throughput is reported as samples/s.
#include "csipos/core/rng.h"
#include "csipos/sim/channel_model.h"
#include "csipos/sim/frequency_response.h"

#include <benchmark/benchmark.h>

namespace csipos::sim {
namespace {

std::vector<pose> random_poses(const scenario& s, std::size_t n) {
  rng r(1);
  std::vector<pose> out;
  for (std::size_t i = 0; i < n; ++i) {
    out.push_back({r.uniform(s.area.x_min, s.area.x_max), r.uniform(s.area.y_min, s.area.y_max),
                   r.uniform(-3, 3), r.uniform(0, 500)});
  }
  return out;
}

void bm_rays(benchmark::State& state) {
  const scenario s = preset("lab-los");
  const channel_model model(s, 1, 0, 600.0);
  const auto poses = random_poses(s, 1024);
  ray_set rays;
  std::size_t k = 0;
  for (auto _ : state) {
    model.rays(0, poses[k++ % poses.size()], rays);
    benchmark::DoNotOptimize(rays.size());
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["rays"] = static_cast<double>(rays.size());
}
BENCHMARK(bm_rays);

void bm_synthesize(benchmark::State& state) {
  const scenario s = preset("lab-los");
  const channel_model model(s, 1, 0, 600.0);
  ray_set rays;
  model.rays(0, random_poses(s, 1)[0], rays);
  std::vector<cf32> csi(256 * 8);
  for (auto _ : state) {
    synthesize_frequency_response(rays, model.numerology(), 4, 2, csi);
    benchmark::DoNotOptimize(csi.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(bm_synthesize);

void bm_measured_packet(benchmark::State& state) {
  const scenario s = preset("lab-los");
  const channel_model model(s, 1, 0, 600.0);
  const auto poses = random_poses(s, 1024);
  ray_set rays;
  std::vector<cf32> csi(256 * 8);
  std::size_t k = 0;
  for (auto _ : state) {
    model.measured_csi(0, poses[k % poses.size()], k, csi, rays);
    ++k;
    benchmark::DoNotOptimize(csi.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(bm_measured_packet);

}  // namespace
}  // namespace csipos::sim

BENCHMARK_MAIN();
