// SPDX-License-Identifier: MIT
#include "csipos/io/fingerprint.h"

#include "csipos/core/error.h"
#include "csipos/core/fnv1a.h"
#include "csipos/io/dataset.h"

#include <fmt/format.h>

#include <span>

namespace csipos::io {

std::string dataset_fingerprint(const dataset_reader& reader, int version) {
  if (version != 1 && version != fingerprint_version) raise("dataset fingerprint version {}: this csipos knows 1 and {}", version, fingerprint_version);
  const auto positions = reader.read_positions();
  const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(positions.data()), positions.size() * sizeof(double));
  const auto hash = fnv1a(bytes, version == 1 ? fnv1a_legacy_offset : fnv1a_offset);
  return fmt::format("{} rows, positions fnv1a {:016x}", reader.num_samples(), hash);
}

int checked_fingerprint_version(std::optional<std::int64_t> recorded, const std::string& where) {
  if (!recorded) return 1;
  if (*recorded < 1 || *recorded > fingerprint_version) {
    raise("{}: attribute 'fingerprint_version' = {}; this csipos knows versions 1 to {}", where, *recorded, fingerprint_version);
  }
  return static_cast<int>(*recorded);
}

}  // namespace csipos::io
