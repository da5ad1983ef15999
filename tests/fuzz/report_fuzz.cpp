// SPDX-License-Identifier: MIT
// libFuzzer target: arbitrary bytes as an MQTT report payload (live/report_message.h). The
// decoder must never crash or allocate beyond the payload, and what it accepts is canonical:
// encoding the decoded report gives back exactly the same bytes (a version 1 payload: the same
// bytes as version 2, with grid id 0 after the model id).
#include "csipos/live/report_message.h"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace csipos::live;
  const auto got = decode_report({data, size});
  if (got.report.has_value() == !got.reject_reason.empty()) __builtin_trap();
  if (got.report) {
    const auto again = encode_report(*got.report);  // throws (a crash here) if accepted were invalid
    std::vector<std::uint8_t> sent(data, data + size);
    if (sent[3] == 1) {
      constexpr std::size_t grid_id_at = 28;  // after magic, version, dims, TX count, flags, time, sequence, model id
      sent[3] = 2;
      sent.insert(sent.begin() + grid_id_at, 8, 0);
    }
    if (again != sent) __builtin_trap();
  }
  return 0;
}
