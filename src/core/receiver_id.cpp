// SPDX-License-Identifier: MIT
#include "csipos/core/receiver_id.h"

#include <fmt/format.h>

namespace csipos {

std::string tx_name(const std::optional<int>& tx) { return tx ? std::to_string(*tx) : std::string("all"); }

std::string label(const receiver_id& r) { return fmt::format("AP '{}', TX {}", r.ap, tx_name(r.tx)); }

}  // namespace csipos
