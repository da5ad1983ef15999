// SPDX-License-Identifier: MIT
#include "csipos/grid/grid_fingerprint.h"

#include "csipos/core/fnv1a.h"

#include <bit>
#include <cstring>

namespace csipos::grid {

std::uint64_t grid_fingerprint(int num_dims, std::span<const double> points_m) {
  static_assert(std::endian::native == std::endian::little, "the fingerprint hashes little-endian float64");
  const auto d = static_cast<std::uint8_t>(num_dims);
  std::uint64_t h = fnv1a(std::span<const std::uint8_t>(&d, 1));
  h = fnv1a(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(points_m.data()), points_m.size_bytes()), h);
  return h == 0 ? 1 : h;
}

}  // namespace csipos::grid
