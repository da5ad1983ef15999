// SPDX-License-Identifier: MIT
// End-to-end inference: CSI of every AP for one sample -> features -> every network
// -> fusion -> position, through model::locator. Loads checkpoints and a test dataset, reports
// batch-1 latency (median and 99th percentile over the test rows) and batched positions/s.
//   bench_locate --data test.h5 --model a.ckpt --model b.ckpt ... [--method gauss]
//                [--precision f32|f16] [--threads 2] [--calls 600] [--batch 1024]
// Prints one JSON line.
#include "csipos/core/heap_policy.h"
#include "csipos/model/checkpoint.h"
#include "csipos/model/locator.h"
#include "csipos/io/dataset.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <algorithm>
#include <chrono>
#include <cmath>

int main(int argc, char** argv) {
  csipos::use_reusable_heap();  // the CLI's allocator policy (core/heap_policy.h)
  std::string data, method = "gauss", precision = "f32";
  std::vector<std::string> models;
  int threads = 2, calls = 600;
  std::size_t batch = 1024;
  CLI::App app("csipos end-to-end inference benchmark");
  app.add_option("--data", data)->required();
  app.add_option("--model", models)->required();
  app.add_option("--method", method);
  app.add_option("--precision", precision);
  app.add_option("--threads", threads);
  app.add_option("--calls", calls);
  app.add_option("--batch", batch);
  CLI11_PARSE(app, argc, argv);
  try {
    using namespace csipos;
    const io::dataset_reader reader(data);
    std::vector<model::inference_model> nets;  // the deployed path: no LibTorch in the loop
    for (const auto& m : models) nets.push_back(model::load_inference_model(m));
    model::locator_config config;
    config.method = fusion::method_from_string(method);
    config.precision = nn::weight_precision_from_string(precision);
    config.threads = threads;
    model::locator loc(std::move(nets), reader.header(), config);
    const std::size_t d = static_cast<std::size_t>(reader.header().num_dims);
    const std::size_t rows = std::min<std::size_t>(reader.num_samples(), 512);
    std::vector<io::dataset_chunk> singles;
    for (std::size_t i = 0; i < rows; ++i) singles.push_back(reader.read(i, 1));
    std::vector<double> x(d), v(d);
    for (int i = 0; i < 30; ++i) loc.locate(singles[static_cast<std::size_t>(i) % rows], x, v);  // warm-up
    std::vector<double> us;
    for (int i = 0; i < calls; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      loc.locate(singles[static_cast<std::size_t>(i) % rows], x, v);
      us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(us.begin(), us.end());
    const auto at = [&](double q) { return us[static_cast<std::size_t>(q * static_cast<double>(us.size() - 1))]; };
    const auto big = reader.read(0, std::min(batch, reader.num_samples()));
    std::vector<double> bx(big.num_samples * d), bv(big.num_samples * d);
    loc.locate(big, bx, bv);
    const auto t0 = std::chrono::steady_clock::now();
    int reps = 0;
    while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < 2.0 || reps < 2) {
      loc.locate(big, bx, bv);
      ++reps;
    }
    const double rate = static_cast<double>(reps) * static_cast<double>(big.num_samples) /
                        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    fmt::print("{{\"networks\": {}, \"method\": \"{}\", \"precision\": \"{}\", \"threads\": {}, "
               "\"latency_median_us\": {:.1f}, \"latency_p99_us\": {:.1f}, \"batch\": {}, \"positions_per_s\": {:.0f}}}\n",
               loc.num_networks(), method, precision, threads, at(0.5), at(0.99), big.num_samples, rate);
  } catch (const std::exception& e) {
    fmt::print(stderr, "bench_locate: {}\n", e.what());
    return 1;
  }
  return 0;
}
