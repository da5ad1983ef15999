// SPDX-License-Identifier: MIT
// csipos: CSI-based indoor positioning with probability fusion. The only place that decides to
// exit: library errors arrive as exceptions and leave as one line on stderr and a status.
#include "commands.h"
#include "csipos/core/heap_policy.h"
#include "csipos/core/check.h"
#include "csipos/core/error.h"

#include <fmt/format.h>

#include <exception>
#include <thread>

namespace csipos::app {

int default_thread_count() {
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

}  // namespace csipos::app

int main(int argc, char** argv) {
  // Large training batches and capture rows allocate and free hundreds of MB; keep freed memory
  // for reuse (core/heap_policy.h: ~1.5x training throughput, measured).
  csipos::use_reusable_heap();
  CLI::App app{"csipos: CSI-based indoor positioning with probability fusion"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "csipos 0.1.0");
  csipos::app::add_simulate_command(app);
  csipos::app::add_sim_stats_command(app);
  csipos::app::add_inspect_command(app);
  csipos::app::add_features_command(app);
  csipos::app::add_train_command(app);
  csipos::app::add_predict_command(app);
  csipos::app::add_evaluate_command(app);
  csipos::app::add_fuse_command(app);
  csipos::app::add_experiment_command(app);
  csipos::app::add_import_command(app);
  csipos::app::add_match_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const csipos::error& e) {
    fmt::print(stderr, "csipos: error: {}\n", e.what());
    return 1;
  } catch (const csipos::internal_error& e) {
    fmt::print(stderr, "csipos: {} (please report this)\n", e.what());
    return 70;
  } catch (const std::exception& e) {
    fmt::print(stderr, "csipos: error: {}\n", e.what());
    return 1;
  }
  return 0;
}
