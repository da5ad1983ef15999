// SPDX-License-Identifier: MIT
#include "bounded_http_server.h"

#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <functional>
#include <thread>

namespace csipos::live {

namespace {

using clock = std::chrono::steady_clock;

// The numeric address and port at one end of a connected socket.
void address_of(int fd, bool peer, std::string& ip, int& port) {
  sockaddr_storage a{};
  socklen_t length = sizeof a;
  const int rc = peer ? ::getpeername(fd, reinterpret_cast<sockaddr*>(&a), &length)
                      : ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &length);
  std::array<char, NI_MAXHOST> host{};
  std::array<char, NI_MAXSERV> service{};
  if (rc != 0 || ::getnameinfo(reinterpret_cast<sockaddr*>(&a), length, host.data(), host.size(), service.data(),
                               service.size(), NI_NUMERICHOST | NI_NUMERICSERV) != 0) {
    ip.clear();
    port = -1;
    return;
  }
  ip = host.data();
  port = std::atoi(service.data());
}

// One connection as httplib reads and writes it: reads buffered (httplib's line reader asks for a
// byte at a time), each request's line and headers due by a deadline, and no read after them.
class connection_stream final : public httplib::Stream {
 public:
  connection_stream(int fd, const std::atomic<bool>& stopping, clock::duration read_timeout, clock::duration write_timeout)
      : fd_(fd), stopping_(stopping), read_timeout_(read_timeout), write_timeout_(write_timeout) {}

  /// Waits up to `idle` for the next request's first byte; its line and headers are then due
  /// within `limit`. False: none came (or the server stops).
  bool begin_request(clock::duration idle, clock::duration limit) {
    if (begin_ == end_ && !wait(POLLIN, clock::now() + idle)) return false;
    reading_ = true;
    deadline_ = clock::now() + limit;
    return true;
  }
  /// The headers are in: any further read is the end of the stream (no route takes a body).
  void end_reading() { reading_ = false; }

  bool is_readable() const override {
    return reading_ && (begin_ < end_ || wait(POLLIN, std::min(clock::now() + read_timeout_, deadline_)));
  }
  ssize_t read(char* out, size_t size) override {
    if (!reading_) return 0;
    if (begin_ == end_) {
      if (!wait(POLLIN, std::min(clock::now() + read_timeout_, deadline_))) return -1;
      ssize_t got = 0;
      do {
        got = ::recv(fd_, buffer_.data(), buffer_.size(), 0);
      } while (got < 0 && errno == EINTR);
      if (got <= 0) return got;
      begin_ = 0;
      end_ = static_cast<std::size_t>(got);
    }
    const auto n = std::min(size, end_ - begin_);
    std::memcpy(out, buffer_.data() + begin_, n);
    begin_ += n;
    return static_cast<ssize_t>(n);
  }
  bool is_writable() const override { return wait(POLLOUT, clock::now() + write_timeout_); }
  ssize_t write(const char* data, size_t size) override {
    if (!is_writable()) return -1;
    ssize_t sent = 0;
    do {
      sent = ::send(fd_, data, size, MSG_NOSIGNAL);
    } while (sent < 0 && errno == EINTR);
    return sent;
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override { address_of(fd_, true, ip, port); }
  void get_local_ip_and_port(std::string& ip, int& port) const override { address_of(fd_, false, ip, port); }
  socket_t socket() const override { return fd_; }

 private:
  // Ready for `events` before `until`; polled in slices so that stopping ends every wait soon.
  // A hang-up or error counts as ready: the read or send that follows says which.
  bool wait(short events, clock::time_point until) const {
    for (;;) {
      if (stopping_) return false;
      const auto left = std::chrono::ceil<std::chrono::milliseconds>(until - clock::now()).count();
      if (left <= 0) return false;
      pollfd p{fd_, events, 0};
      const int rc = ::poll(&p, 1, static_cast<int>(std::min<long long>(left, 200)));
      if (rc > 0) return true;
      if (rc < 0 && errno != EINTR) return false;
    }
  }

  int fd_;
  const std::atomic<bool>& stopping_;
  clock::duration read_timeout_, write_timeout_;
  clock::time_point deadline_{};
  bool reading_ = false;
  std::array<char, 4096> buffer_{};
  std::size_t begin_ = 0, end_ = 0;
};

// A thread for each connection; shutdown() waits for them all.
class thread_per_connection final : public httplib::TaskQueue {
 public:
  void enqueue(std::function<void()> fn) override {
    {
      std::lock_guard lock(mutex_);
      ++running_;
    }
    std::thread([this, fn = std::move(fn)] {
      fn();
      std::lock_guard lock(mutex_);
      if (--running_ == 0) idle_.notify_all();
    }).detach();
  }
  void shutdown() override {
    std::unique_lock lock(mutex_);
    idle_.wait(lock, [this] { return running_ == 0; });
  }

 private:
  std::mutex mutex_;
  std::condition_variable idle_;
  int running_ = 0;
};

template <typename Rep>
clock::duration seconds_and_micros(Rep seconds, Rep micros) {
  return std::chrono::seconds(seconds) + std::chrono::microseconds(micros);
}

}  // namespace

bounded_http_server::bounded_http_server(const connection_limits& limits) : limits_(limits) {
  new_task_queue = [] { return new thread_per_connection; };
  // httplib's default adds SO_REUSEPORT, with which a second service binds the same port and the
  // kernel splits the visitors between the two pages. SO_REUSEADDR alone: a restart still binds
  // at once (TIME_WAIT), a second server on a taken port is refused.
  set_socket_options([](socket_t sock) {
    const int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
}

bool bounded_http_server::admit(const std::string& address) {
  std::lock_guard lock(mutex_);
  if (connections_ >= limits_.max_connections) return false;
  if (const auto it = reading_.find(address); it != reading_.end() && it->second >= limits_.max_reading_per_address) return false;
  ++reading_[address];
  ++connections_;
  return true;
}

void bounded_http_server::set_reading(const std::string& address, bool reading) {
  std::lock_guard lock(mutex_);
  if (reading) {
    ++reading_[address];
  } else if (--reading_[address] == 0) {
    reading_.erase(address);
  }
}

bool bounded_http_server::process_and_close_socket(socket_t sock) {
  std::string address;
  int port = 0;
  address_of(sock, true, address, port);
  if (!admit(address)) {
    ++refused_;
    ::shutdown(sock, SHUT_RDWR);
    ::close(sock);
    return false;
  }
  connection_stream stream(sock, stopping_, seconds_and_micros(read_timeout_sec_, read_timeout_usec_),
                           seconds_and_micros(write_timeout_sec_, write_timeout_usec_));
  bool ok = false;
  bool reading = true;  // counted in reading_ (admit counted it)
  for (auto left = keep_alive_max_count_; left > 0 && !stopping_; --left) {
    if (!reading) set_reading(address, reading = true);
    if (!stream.begin_request(std::chrono::seconds(keep_alive_timeout_sec_), limits_.request_read_limit)) break;
    bool closed = false;
    ok = process_request(stream, left == 1, closed, [&](httplib::Request& request) {
      stream.end_reading();
      set_reading(address, reading = false);
      request.ranges.clear();
      // A body is never read: after a request that announces one the connection ends, or its
      // bytes would be taken for the next request.
      const bool announces_body = request.has_header("Transfer-Encoding") ||
                                  (request.has_header("Content-Length") && request.get_header_value("Content-Length") != "0");
      if ((request.method != "GET" && request.method != "HEAD") || announces_body) closed = true;
    });
    if (!ok || closed || reading) break;  // reading: the request never parsed (or came too slowly)
  }
  if (reading) set_reading(address, false);
  {
    std::lock_guard lock(mutex_);
    --connections_;
  }
  ::shutdown(sock, SHUT_RDWR);
  ::close(sock);
  return ok;
}

}  // namespace csipos::live
