// SPDX-License-Identifier: MIT
// libFuzzer target: arbitrary bytes as an Intel 5300 log.
#include "csipos/core/error.h"
#include "csipos/capture/intel5300.h"

#include <cmath>
#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace csipos::capture;
  try {
    intel5300_import_options o;
    o.raw = size > 0 && (data[0] & 1);
    const auto c = import_intel5300_bytes({data, size}, o);
    if (c.csi.size() != c.num_rows() * c.row_size()) __builtin_trap();
  } catch (const csipos::error&) {
  }
  return 0;
}
