// SPDX-License-Identifier: MIT
// A NIC's 32-bit clock, which wraps (the Intel 5300's and ESP32's microseconds after 71.6 min,
// FeitCSI's 320 MHz FTM ticks after 13.4 s), unwrapped over its readings in order: the first
// reading as it is, so consecutive files line up, then each step modulo 2^32.
#pragma once

#include <cstdint>
#include <optional>

namespace csipos::capture {

class wrapping_clock {
 public:
  /// The unwrapped value of `reading`, in the clock's own ticks.
  double next(std::uint32_t reading) {
    unwrapped_ = last_ ? unwrapped_ + static_cast<double>(static_cast<std::uint32_t>(reading - *last_)) : static_cast<double>(reading);
    last_ = reading;
    return unwrapped_;
  }

 private:
  std::optional<std::uint32_t> last_;
  double unwrapped_ = 0.0;
};

}  // namespace csipos::capture
