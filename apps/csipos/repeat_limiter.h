// SPDX-License-Identifier: MIT
// A log line that may repeat every second (a broker that keeps closing the connection, two
// services fighting over one session) is printed at most once per interval, with how many were
// left out meanwhile: the log stays readable and still says it goes on.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <string_view>

namespace csipos::app {

class repeat_limiter {
 public:
  explicit repeat_limiter(std::chrono::seconds interval = std::chrono::seconds(30)) : interval_(interval) {}

  /// Whether to print `line` now; when it is printed after repeats were left out, `line` gains
  /// " (N more times in the last S s)". Thread-safe (the network thread calls it).
  bool admit(std::string& line) {
    const auto now = std::chrono::steady_clock::now();
    const std::lock_guard lock(mutex_);
    auto& s = seen_[line];
    if (s.printed && now - s.last_printed < interval_) {
      ++s.left_out;
      return false;
    }
    if (s.left_out > 0) line += " (" + std::to_string(s.left_out) + " more times in the last " + std::to_string(interval_.count()) + " s)";
    s = {.printed = true, .last_printed = now, .left_out = 0};
    return true;
  }

 private:
  struct state {
    bool printed = false;
    std::chrono::steady_clock::time_point last_printed{};
    std::uint64_t left_out = 0;
  };
  std::chrono::seconds interval_;
  std::mutex mutex_;
  std::map<std::string, state, std::less<>> seen_;
};

}  // namespace csipos::app
