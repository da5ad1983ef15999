// SPDX-License-Identifier: MIT
// libFuzzer target: arbitrary bytes as a FeitCSI capture. The first byte selects a shape (its
// bits 0-2 the tone count to keep, of 52, 56, 114, 242, 484, 996, 1992, or any), the rest is the file.
#include "csipos/core/error.h"
#include "csipos/capture/record_stream.h"
#include "csipos/capture/feitcsi.h"

#include <array>
#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace csipos::capture;
  if (size == 0) return 0;
  try {
    feitcsi_import_options o;
    constexpr std::array<int, 7> tones{52, 56, 114, 242, 484, 996, 1992};
    if ((data[0] & 7) < 7) o.shape.num_tones = tones[data[0] & 7] - (data[0] & 8 ? 4 : 0);
    const auto c = import_feitcsi_bytes({data + 1, size - 1}, o);
    if (c.csi.size() != c.num_rows() * c.row_size()) __builtin_trap();
    if (c.report.rows_kept != c.num_rows()) __builtin_trap();
  } catch (const csipos::error&) {
  }
  // The same bytes as a live stream: cut into records, each decoded onto a fixed grid (HT20 2 x 1).
  try {
    static const auto grid = [] {
      auto g = csipos::vht_numerology(20e6, 5.18e9);
      g.used_subcarriers.clear();
      for (int s = -28; s <= 28; ++s) {
        if (s != 0 && s != -21 && s != -7 && s != 7 && s != 21) g.used_subcarriers.push_back(s + 32);
      }
      return g;
    }();
    record_decoder decoder(record_format::feitcsi, grid, 2, 1);
    record_clock clock(record_format::feitcsi);
    std::span<const std::uint8_t> rest(data + 1, size - 1);
    while (!rest.empty()) {
      const auto n = record_length(record_format::feitcsi, rest);
      if (n == 0 || n > rest.size()) break;
      const auto t = clock.next(rest.first(n));
      if (const auto row = decoder.decode(rest.first(n), t.value_or(0.0)); row && row->csi.size() != 64 * 2) __builtin_trap();
      rest = rest.subspan(n);
    }
  } catch (const csipos::error&) {
  }
  return 0;
}
