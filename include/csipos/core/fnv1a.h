// SPDX-License-Identifier: MIT
// FNV-1a, 64 bits: the content hash of identities csipos sends or compares (a report's model
// id, a device's partition). Not for security.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>

namespace csipos {

inline constexpr std::uint64_t fnv1a_offset = 14695981039346656037ull;

/// Continues hash `h` over `bytes` (start from fnv1a_offset).
constexpr std::uint64_t fnv1a(std::span<const std::uint8_t> bytes, std::uint64_t h = fnv1a_offset) {
  for (const std::uint8_t b : bytes) h = (h ^ b) * 1099511628211ull;
  return h;
}
constexpr std::uint64_t fnv1a(std::string_view text, std::uint64_t h = fnv1a_offset) {
  for (const char c : text) h = (h ^ static_cast<std::uint8_t>(c)) * 1099511628211ull;
  return h;
}

}  // namespace csipos
