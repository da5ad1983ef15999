// SPDX-License-Identifier: MIT
// Reading the AX200/AX210 tools' little-endian records in place (FeitCSI, PicoScenes, and the
// live record stream that cuts them).
#pragma once

#include "csipos/core/complex.h"

#include <bit>
#include <cstdint>
#include <cstring>
#include <span>

namespace csipos::capture {

template <typename T>
T read_le(std::span<const std::uint8_t> b, std::size_t at) {
  static_assert(std::endian::native == std::endian::little, "the files are little-endian, read in place");
  T v;
  std::memcpy(&v, b.data() + at, sizeof v);
  return v;
}

/// The firmware's int16 (real, imaginary) pairs: `out.size()` of them from `bytes`.
inline void decode_int16_pairs(std::span<const std::uint8_t> bytes, std::span<cf32> out) {
  for (std::size_t k = 0; k < out.size(); ++k) {
    out[k] = cf32(static_cast<float>(read_le<std::int16_t>(bytes, 4 * k)), static_cast<float>(read_le<std::int16_t>(bytes, 4 * k + 2)));
  }
}

}  // namespace csipos::capture
