// SPDX-License-Identifier: MIT
// libFuzzer target: arbitrary text as an ESP32-CSI-Tool CSV log, both training fields.
#include "csipos/core/error.h"
#include "csipos/capture/esp32.h"

#include <cstddef>
#include <cstdint>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace csipos::capture;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  for (const auto ltf : {esp32_ltf::lltf, esp32_ltf::htltf}) {
    esp32_import_options o;
    o.ltf = ltf;
    try {
      const auto c = import_esp32_text(text, o);
      if (c.csi.size() != c.num_rows() * c.row_size()) __builtin_trap();
    } catch (const csipos::error&) {
    }
  }
  return 0;
}
