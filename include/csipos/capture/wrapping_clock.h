// SPDX-License-Identifier: MIT
// A NIC's 32-bit clock, which wraps (the Intel 5300's and ESP32's microseconds after 71.6 min,
// FeitCSI's 320 MHz FTM ticks after 13.4 s), unwrapped over its readings in order: the first
// reading as it is, so consecutive files line up, then each step modulo 2^32 - except a step
// of more than 7/8 of the range, which is a step back (a record out of order, a clock that
// restarted) by the rest: taken forward, one swapped record would move every later row by a
// whole period. So forward gaps up to 7/8 of the period (62 min; 11.7 s for FeitCSI) and steps
// back up to 1/8 (9 min; 1.7 s) read as they were.
#pragma once

#include <cstdint>
#include <optional>

namespace csipos::capture {

class wrapping_clock {
 public:
  /// The unwrapped value of `reading`, in the clock's own ticks.
  double next(std::uint32_t reading) {
    if (!last_) {
      unwrapped_ = static_cast<double>(reading);
    } else {
      const std::uint32_t forward = reading - *last_;  // modulo 2^32
      constexpr std::uint32_t back_beyond = 0xE0000000u;  // 7/8 of the range
      unwrapped_ += forward > back_beyond ? -static_cast<double>(std::uint32_t(*last_ - reading)) : static_cast<double>(forward);
    }
    last_ = reading;
    return unwrapped_;
  }

 private:
  std::optional<std::uint32_t> last_;
  double unwrapped_ = 0.0;
};

}  // namespace csipos::capture
