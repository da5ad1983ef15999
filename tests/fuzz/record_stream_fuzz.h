// SPDX-License-Identifier: MIT
// Shared by the FeitCSI and PicoScenes fuzz targets: the bytes as a live stream, as `csipos agent
// --follow` reads it - cut into records, each timed and decoded onto a fixed grid (HT20, 2 x 1).
#pragma once

#include "csipos/core/error.h"
#include "csipos/capture/record_stream.h"

#include <cstddef>
#include <cstdint>
#include <span>

inline void fuzz_record_stream(csipos::capture::record_format format, std::span<const std::uint8_t> bytes) {
  using namespace csipos::capture;
  static const auto grid = [] {
    auto g = csipos::vht_numerology(20e6, 5.18e9);
    g.used_subcarriers.clear();
    for (int s = -28; s <= 28; ++s) {
      if (s != 0 && s != -21 && s != -7 && s != 7 && s != 21) g.used_subcarriers.push_back(s + 32);
    }
    return g;
  }();
  try {
    record_decoder decoder(format, grid, 2, 1);
    record_clock clock(format);
    while (!bytes.empty()) {
      const auto n = record_length(format, bytes);
      if (n == 0 || n > bytes.size()) break;
      const auto t = clock.next(bytes.first(n));
      if (const auto row = decoder.decode(bytes.first(n), t.value_or(0.0)); row && row->csi.size() != 64 * 2) __builtin_trap();
      bytes = bytes.subspan(n);
    }
  } catch (const csipos::error&) {
  }
}
