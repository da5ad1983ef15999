// SPDX-License-Identifier: MIT
// The one thread fan-out csipos uses outside OpenMP regions: body(i) for i in [0, n) on a few
// std::threads (the calling thread is one of them), the first exception rethrown on the caller
// once every thread has stopped. Which i a thread gets is not fixed; callers that need
// bit-identical results for any thread count make each i a fixed piece of work (the feature
// extractor's blocks, a simulated row).
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace csipos {

template <typename Body>
void parallel_for(std::size_t n, int num_threads, Body&& body) {
  std::atomic<std::size_t> next{0};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto worker = [&] {
    try {
      for (std::size_t i = next++; i < n; i = next++) body(i);
    } catch (...) {
      const std::lock_guard lock(failure_mutex);
      if (!failure) failure = std::current_exception();
      next = n;  // the others stop at their next item
    }
  };
  const auto extra = static_cast<std::size_t>(std::max(1, num_threads)) - 1;
  std::vector<std::thread> threads;
  threads.reserve(std::min(extra, n));
  try {
    for (std::size_t t = 0; t < extra && t + 1 < n; ++t) threads.emplace_back(worker);
  } catch (...) {
    // No more threads (a system limit): the ones started and this one do the work.
  }
  worker();
  for (auto& t : threads) t.join();
  if (failure) std::rethrow_exception(failure);
}

}  // namespace csipos
