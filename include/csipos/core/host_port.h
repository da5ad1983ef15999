// SPDX-License-Identifier: MIT
// A network address as users write it on the command line, HOST:PORT (the agent's --listen, the
// service's --http): the host is everything before the last ':', the port a whole number
// 0..65535 after it.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace csipos {

struct host_port {
  std::string host;
  int port = 0;
};

/// HOST:PORT, or nullopt when there is no ':' or the port is not a whole number in 0..65535.
std::optional<host_port> parse_host_port(std::string_view text);

}  // namespace csipos
