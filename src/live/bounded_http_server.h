// SPDX-License-Identifier: MIT
// An httplib::Server whose connections cannot hold the live map page hostage. cpp-httplib 0.11
// bounds each read by a timeout but not a request as a whole, runs every connection on one fixed
// pool, and reads a body for every POST whether or not a route takes one: so 64 clients that send
// a header line a second, or a POST that never ends its body, kept the page from everyone else.
// Here:
//   - each connection runs on a thread of its own (a slow one never waits behind another), at
//     most max_connections at once (more are closed at once);
//   - a request's line and headers must arrive within request_read_limit of its first byte, or
//     the connection is closed;
//   - one address may have at most max_reading_per_address connections reading a request at
//     once (more are closed at once); the page's own event streams are bounded apart (503);
//   - no body is read (the page takes none): a request other than GET or HEAD, or one that
//     announces a body, is answered at once and its connection closed;
//   - the port is not shared (no SO_REUSEPORT): a second server on it is refused;
//   - a Range header is ignored (the page is small; 200 overlapping ranges made 1.3 MB of 15 kB).
// Private to live_http: only map_server.cpp includes it.
#pragma once

#include <httplib.h>

#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <string>

namespace csipos::live {

struct connection_limits {
  std::chrono::milliseconds request_read_limit{10000};
  int max_reading_per_address = 8;
  int max_connections = 80;
};

class bounded_http_server final : public httplib::Server {
 public:
  explicit bounded_http_server(const connection_limits& limits);
  /// Ends every connection's wait within a fraction of a second (call before stop()).
  void begin_stopping() { stopping_ = true; }
  /// Connections closed at once by the limits above, since the start.
  std::uint64_t refused() const { return refused_; }

 private:
  // Overrides httplib's (private virtual): one connection, its keep-alive requests in turn.
  bool process_and_close_socket(socket_t sock) override;
  bool admit(const std::string& address);
  void set_reading(const std::string& address, bool reading);

  connection_limits limits_;
  std::atomic<bool> stopping_{false};
  std::atomic<std::uint64_t> refused_{0};
  std::mutex mutex_;
  int connections_ = 0;
  std::map<std::string, int> reading_;  // address -> its connections now reading a request
};

}  // namespace csipos::live
