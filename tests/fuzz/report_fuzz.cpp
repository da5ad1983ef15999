// SPDX-License-Identifier: MIT
// libFuzzer target: arbitrary bytes as an MQTT report payload (live/report_message.h). The
// decoder must never crash or allocate beyond the payload, and what it accepts is canonical:
// encoding the decoded report gives back exactly the same bytes.
#include "csipos/live/report_message.h"

#include <algorithm>
#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace csipos::live;
  const auto got = decode_report({data, size});
  if (got.report.has_value() == !got.reject_reason.empty()) __builtin_trap();
  if (got.report) {
    const auto again = encode_report(*got.report);  // throws (a crash here) if accepted were invalid
    if (!std::equal(again.begin(), again.end(), data, data + size)) __builtin_trap();
  }
  return 0;
}
