// SPDX-License-Identifier: MIT
#include "csipos/core/partial_files.h"

#include <unistd.h>

#include <array>
#include <atomic>
#include <csignal>
#include <cstring>

namespace csipos {
namespace {

constexpr int max_slots = 64;
constexpr std::size_t max_path = 4096;

// Fixed storage the handler can read without allocating or locking. A writer claims a free
// slot, writes its path, then marks it live; the handler reads live slots only; a slot stops
// being live before it is freed for reuse.
struct slot {
  std::atomic<bool> claimed{false}, live{false};
  std::array<char, max_path> path{};
};
std::array<slot, max_slots> slots;
std::atomic<bool> installed{false};

extern "C" void remove_partials_and_reraise(int signal_number) {
  for (auto& s : slots) {
    if (s.live.load()) ::unlink(s.path.data());  // async-signal-safe
  }
  std::signal(signal_number, SIG_DFL);
  std::raise(signal_number);
}

}  // namespace

void install_partial_cleanup() {
  if (installed.exchange(true)) return;
  std::signal(SIGINT, remove_partials_and_reraise);
  std::signal(SIGTERM, remove_partials_and_reraise);
}

partial_registration::partial_registration(const std::filesystem::path& path) {
  const auto& text = path.native();
  if (text.size() + 1 > max_path) return;
  for (int i = 0; i < max_slots; ++i) {
    auto& s = slots[static_cast<std::size_t>(i)];
    bool expected = false;
    if (!s.claimed.compare_exchange_strong(expected, true)) continue;
    std::memcpy(s.path.data(), text.c_str(), text.size() + 1);
    s.live.store(true);
    slot_ = i;
    return;
  }
}

partial_registration::~partial_registration() {
  if (slot_ < 0) return;
  auto& s = slots[static_cast<std::size_t>(slot_)];
  s.live.store(false);
  s.claimed.store(false);
}

}  // namespace csipos
