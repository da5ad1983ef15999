// SPDX-License-Identifier: MIT
#include "csipos/core/stop_request.h"

#include <atomic>
#include <csignal>

namespace csipos {
namespace {

// Lock-free, so the handler may set it.
std::atomic<bool> requested{false};
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" void on_stop_signal(int) { requested.store(true); }

}  // namespace

void install_stop_request_handlers() {
  struct sigaction stop{};
  stop.sa_handler = on_stop_signal;
  sigemptyset(&stop.sa_mask);
  sigaction(SIGTERM, &stop, nullptr);
  sigaction(SIGINT, &stop, nullptr);
  sigaction(SIGHUP, &stop, nullptr);  // the terminal closed: a stop, not a death that loses the counters
}

bool stop_requested() { return requested.load(); }
void request_stop() { requested.store(true); }
void clear_stop_request() { requested.store(false); }

}  // namespace csipos
