// SPDX-License-Identifier: MIT
// FNV-1a, 64 bits: the content hash of identities csipos records, sends or compares (a
// dataset's fingerprint, a checkpoint's weights checksum, a report's model id, a device's
// partition). Not for security.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>

namespace csipos {

inline constexpr std::uint64_t fnv1a_offset = 14695981039346656037ull;
/// The offset basis csipos's first dataset fingerprints and weights checksums were computed
/// with, a digit short of FNV-1a's. Kept only to verify files written with it (their version
/// says so: io::dataset_fingerprint's version 1, a checkpoint's csipos_weights_fnv1a).
inline constexpr std::uint64_t fnv1a_legacy_offset = 1469598103934665603ull;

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
