// SPDX-License-Identifier: MIT
#include "csipos/core/names.h"

#include <cstddef>

namespace csipos {

bool valid_name(std::string_view name) {
  constexpr std::size_t max_length = 64;
  if (name.empty() || name.size() > max_length) return false;
  for (const char c : name) {
    if (c <= ' ' || c > '~' || c == '/' || c == '+' || c == '#') return false;
  }
  return true;
}

}  // namespace csipos
