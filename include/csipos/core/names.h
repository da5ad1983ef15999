// SPDX-License-Identifier: MIT
// The names the system carries between its parts: a site, an AP, a device. A dataset's AP name
// is the name an agent publishes under (--ap) and the topics carry, so it obeys their rules.
#pragma once

#include <string_view>

namespace csipos {

/// 1..64 printable ASCII bytes without '/', '+', '#' or spaces: the characters MQTT gives a
/// meaning in topics.
bool valid_name(std::string_view name);

}  // namespace csipos
