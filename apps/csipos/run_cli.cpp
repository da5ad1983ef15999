// SPDX-License-Identifier: MIT
#include "commands.h"
#include "csipos/core/check.h"
#include "csipos/core/error.h"
#include "csipos/core/heap_policy.h"

#include <fmt/format.h>

#include <algorithm>
#include <exception>
#include <thread>

namespace csipos::app {

int default_thread_count() {
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

int run_cli(CLI::App& app, int argc, char** argv) {
  // Large training batches and capture rows allocate and free hundreds of MB; keep freed memory
  // for reuse (core/heap_policy.h: ~1.5x training throughput, measured).
  use_reusable_heap();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const error& e) {
    fmt::print(stderr, "csipos: error: {}\n", e.what());
    return 1;
  } catch (const internal_error& e) {
    fmt::print(stderr, "csipos: {} (please report this)\n", e.what());
    return 70;
  } catch (const std::exception& e) {
    fmt::print(stderr, "csipos: error: {}\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace csipos::app
