// SPDX-License-Identifier: MIT
// libFuzzer target: arbitrary bytes as a PicoScenes capture. The first byte selects a shape (its
// bits 0-1 the RX count to keep, 0: any), the rest is the file.
#include "csipos/core/error.h"
#include "record_stream_fuzz.h"
#include "csipos/capture/picoscenes.h"

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace csipos::capture;
  if (size == 0) return 0;
  try {
    picoscenes_import_options o;
    if ((data[0] & 3) != 0) o.shape.num_rx = data[0] & 3;
    const auto c = import_picoscenes_bytes({data + 1, size - 1}, o);
    if (c.csi.size() != c.num_rows() * c.row_size()) __builtin_trap();
    if (c.report.rows_kept != c.num_rows()) __builtin_trap();
  } catch (const csipos::error&) {
  }
  fuzz_record_stream(record_format::picoscenes, {data + 1, size - 1});
  return 0;
}
