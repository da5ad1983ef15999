// SPDX-License-Identifier: MIT
// Always-on checks for programmer errors (broken invariants, mismatched spans), in the spirit of
// Ceres' CHECK. Unlike assert they survive NDEBUG; unlike abort they throw, so library code never
// ends the process: csipos::internal_error reaches the application, which reports it with file and
// line. Input validation uses csipos::error (error.h), never these macros.
#pragma once

#include <fmt/format.h>

#include <stdexcept>
#include <string>

namespace csipos {

/// A violated internal invariant: a bug in csipos or in the calling code, not bad input.
class internal_error : public std::logic_error {
 public:
  explicit internal_error(const std::string& message) : std::logic_error(message) {}
};

namespace detail {
[[noreturn]] void check_failed(const char* file, int line, const char* condition,
                               const std::string& detail);
}  // namespace detail

}  // namespace csipos

/// CSIPOS_CHECK(cond) or CSIPOS_CHECK(cond, "fmt {}", args...): throws internal_error on failure.
#define CSIPOS_CHECK(condition, ...)                                                        \
  do {                                                                                      \
    if (!(condition)) [[unlikely]] {                                                        \
      ::csipos::detail::check_failed(__FILE__, __LINE__, #condition,                        \
                                     ::fmt::format("" __VA_ARGS__));                          \
    }                                                                                       \
  } while (false)

/// CSIPOS_CHECK_EQ(a, b): like CSIPOS_CHECK(a == b) but reports both values.
#define CSIPOS_CHECK_EQ(a, b)                                                                \
  do {                                                                                       \
    const auto& csipos_check_a_ = (a);                                                       \
    const auto& csipos_check_b_ = (b);                                                       \
    if (!(csipos_check_a_ == csipos_check_b_)) [[unlikely]] {                                \
      ::csipos::detail::check_failed(__FILE__, __LINE__, #a " == " #b,                       \
                                     ::fmt::format("{} vs {}", csipos_check_a_, csipos_check_b_)); \
    }                                                                                        \
  } while (false)
