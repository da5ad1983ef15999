// SPDX-License-Identifier: MIT
// The one error style of csipos: bad input from outside (files, packets, configs, the command
// line) throws csipos::error at the module boundary, with a lowercase one-line message that names
// the offending thing, e.g. "cannot read 'x.h5': /ap/0/csi has 3 dimensions, expected 4".
#pragma once

#include <fmt/format.h>

#include <stdexcept>
#include <string>
#include <utility>

namespace csipos {

/// Bad input from outside the program. Applications print what() and exit non-zero.
class error : public std::runtime_error {
 public:
  explicit error(const std::string& message) : std::runtime_error(message) {}
};

/// Throws csipos::error with a fmt-formatted message.
template <typename... Args>
[[noreturn]] void raise(fmt::format_string<Args...> format, Args&&... args) {
  throw error(fmt::format(format, std::forward<Args>(args)...));
}

}  // namespace csipos
