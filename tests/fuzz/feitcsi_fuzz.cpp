// SPDX-License-Identifier: MIT
// libFuzzer target: arbitrary bytes as a FeitCSI capture. The first byte selects a shape (its
// bits 0-2 the tone count to keep, of 52, 56, 114, 242, 484, 996, 1992, or any), the rest is the file.
#include "csipos/core/error.h"
#include "record_stream_fuzz.h"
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
  fuzz_record_stream(record_format::feitcsi, {data + 1, size - 1});
  return 0;
}
