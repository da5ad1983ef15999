// SPDX-License-Identifier: MIT
// The live map page: an HTTP server (cpp-httplib, linked privately) that shows the
// site's floor - its target area with a 0.5 m grid and the APs - and every device's position,
// 95 % ellipse and trail, updated as the fusion service publishes them (server-sent events, no
// polling). Routes:
//   GET /        the page (one self-contained HTML file: no script or style from elsewhere), the
//                floor and each device's recent positions written in, so it is drawn as it loads
//   GET /site    the floor as JSON {"site", "area_min_m", "area_max_m", "aps": [{"name", "position_m"}]}
//   GET /events  text/event-stream: first each device's recent positions (not with ?since=now),
//                then every new one; each event's data is the position message (live/position_fix.h)
// Bounded: at most max_clients event streams (more get 503), each with a queue of at most
// queue_length messages (a slow browser loses its oldest, counted); trail_length positions kept
// per device (of at most 1,024 devices) for newcomers. Hostile clients hold nothing for long
// (src/live/bounded_http_server.h): a thread per connection, at most max_clients + 64 at once;
// a request's headers due within 10 s of its first byte; at most 8 connections of one address
// reading a request at once; no body read (other methods get 405); Range ignored.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace csipos::live {

struct map_site {
  std::string site;
  /// The floor's extent [D] (the first two axes are drawn); empty: the page fits the positions.
  std::vector<double> area_min_m, area_max_m;
  struct ap {
    std::string name;
    std::optional<std::array<double, 3>> position_m;
  };
  std::vector<ap> aps;
};

struct map_server_config {
  /// IPv4 address and port to listen on (port 0: any free port, see map_server::port()).
  std::string host = "127.0.0.1";
  int port = 8080;
  int max_clients = 16;
  int queue_length = 1000;
  int trail_length = 100;
};

class map_server {
 public:
  /// Binds and starts serving on its own threads; throws csipos::error "map page <host>:<port>:
  /// cannot listen" when the address is taken or invalid.
  map_server(const map_server_config& config, map_site site);
  ~map_server();
  map_server(const map_server&) = delete;
  map_server& operator=(const map_server&) = delete;

  /// The port it listens on.
  int port() const;
  /// Sends a position message (JSON text with a "device" field) to every open page.
  void push(const std::string& device, const std::string& position_json);
  /// Messages a slow page lost (its queue was full).
  std::uint64_t dropped() const;
  /// Stops serving (also done by the destructor); open event streams end.
  void stop();

 private:
  struct impl;
  std::unique_ptr<impl> impl_;
};

/// The page's HTML (exposed for tests).
const char* map_page_html();

}  // namespace csipos::live
