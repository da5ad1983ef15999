// SPDX-License-Identifier: MIT
#include "csipos/core/host_port.h"

#include <charconv>

namespace csipos {

std::optional<host_port> parse_host_port(std::string_view text) {
  const auto colon = text.rfind(':');
  if (colon == std::string_view::npos) return std::nullopt;
  const auto digits = text.substr(colon + 1);
  int port = -1;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), port);
  if (digits.empty() || ec != std::errc() || end != digits.data() + digits.size() || port < 0 || port > 65535) return std::nullopt;
  return host_port{std::string(text.substr(0, colon)), port};
}

}  // namespace csipos
