// SPDX-License-Identifier: MIT
// libFuzzer target: arbitrary bytes as a pcap capture through the Nexmon importer, for every
// chip's decoder. Errors (an unreadable capture) are fine; crashes, leaks, UB and unbounded
// allocations are not.
#include "csipos/core/error.h"
#include "csipos/capture/nexmon_import.h"

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace csipos::capture;
  // The first byte picks the chip and the options; the rest is the capture.
  if (size < 1) return 0;
  nexmon_import_options o;
  o.decode.chip = static_cast<nexmon_chip>(data[0] & 3);
  o.decode.q_before_i = (data[0] & 4) != 0;
  o.phy_status_words = (data[0] & 8) != 0;
  if (data[0] & 16) o.num_rx = 4, o.num_tx = 2;
  try {
    const auto c = import_nexmon_bytes({data + 1, size - 1}, o);
    if (c.csi.size() != c.num_rows() * c.row_size()) __builtin_trap();
  } catch (const csipos::error&) {
  }
  return 0;
}
