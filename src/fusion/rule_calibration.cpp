// SPDX-License-Identifier: MIT
#include "csipos/fusion/rule_calibration.h"

#include <algorithm>

namespace csipos::fusion {

bool fits_receivers(const rule_calibration& c, std::span<const receiver_id> receivers) {
  return receivers.size() == c.receivers.size() &&
         std::all_of(receivers.begin(), receivers.end(), [&](const receiver_id& r) {
           return std::count(c.receivers.begin(), c.receivers.end(), r) == std::count(receivers.begin(), receivers.end(), r);
         });
}

}  // namespace csipos::fusion
