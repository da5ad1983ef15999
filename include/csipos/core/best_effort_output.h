// SPDX-License-Identifier: MIT
// Output that must not end the process when it cannot be written: a service's log lines (its
// stderr may be a pipe whose reader went away, a log collector restarting) and the last words of
// a command that is already failing. fmt::print throws on a write error; these swallow it.
#pragma once

#include <fmt/format.h>

#include <cstdio>
#include <string_view>
#include <utility>

namespace csipos {

/// Writes `text` to `stream` and flushes it, ignoring every failure (EPIPE, ENOSPC, EIO).
void write_best_effort(std::FILE* stream, std::string_view text) noexcept;

/// fmt::print that never throws: a line that cannot be written is lost, not fatal.
template <typename... Args>
void print_best_effort(std::FILE* stream, fmt::format_string<Args...> format, Args&&... args) noexcept {
  try {
    write_best_effort(stream, fmt::format(format, std::forward<Args>(args)...));
  } catch (...) {  // formatting's own bad_alloc: the line is lost, as a failed write would be
  }
}

/// Long-running processes (the agent, the fusion service) ignore SIGPIPE, so a closed stdout or
/// stderr is a failed write (EPIPE), not the end of the service.
void ignore_sigpipe();

}  // namespace csipos
