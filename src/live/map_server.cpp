// SPDX-License-Identifier: MIT
#include "csipos/live/map_server.h"

#include "bounded_http_server.h"
#include "csipos/core/error.h"

#include <httplib.h>
#include <netdb.h>
#include <sys/socket.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <set>
#include <thread>

namespace csipos::live {

namespace {

// Why a bind to host:port fails, as the system says it: httplib's bind only answers yes or no. A
// plain socket with httplib's SO_REUSEADDR tries the same address.
std::string bind_failure(const std::string& host, int port) {
  addrinfo hints{};
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE;
  addrinfo* found = nullptr;
  const auto service = std::to_string(port);
  if (const int rc = ::getaddrinfo(host.c_str(), service.c_str(), &hints, &found); rc != 0) return ::gai_strerror(rc);
  std::string why = "cannot listen";
  for (const addrinfo* a = found; a != nullptr; a = a->ai_next) {
    const int fd = ::socket(a->ai_family, a->ai_socktype, a->ai_protocol);
    if (fd < 0) {
      why = std::strerror(errno);
      continue;
    }
    const int one = 1;
    ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    const bool bound = ::bind(fd, a->ai_addr, a->ai_addrlen) == 0;
    why = bound ? "cannot listen" : std::strerror(errno);
    ::close(fd);
    if (!bound) break;
  }
  ::freeaddrinfo(found);
  return why;
}

// Connections besides the event streams at once, at most: page loads, /site, keep-alive.
constexpr int max_other_connections = 64;

// Devices whose trails are kept for newcomers, at most.
constexpr std::size_t max_trails = 1024;

// JSON text safe inside a <script> element: '<' as its \u003c escape, so no name or value can
// open a comment or close the element.
std::string script_safe(const std::string& json) {
  std::string out;
  out.reserve(json.size());
  for (const char c : json) {
    if (c == '<') {
      out += "\\u003c";
    } else {
      out += c;
    }
  }
  return out;
}

// One open event stream: the messages waiting for it.
struct stream {
  std::deque<std::string> queue;
};

}  // namespace

struct map_server::impl {
  map_server_config config;
  std::string site_json;
  bounded_http_server server;
  std::thread thread;
  int port = 0;

  std::mutex mutex;
  std::condition_variable changed;
  std::set<std::shared_ptr<stream>> streams;
  std::map<std::string, std::deque<std::string>> trails;  // device -> its recent positions
  std::uint64_t dropped = 0;
  bool stopping = false;

  explicit impl(const map_server_config& c)
      : config(c), server(connection_limits{.max_connections = c.max_clients + max_other_connections}) {}
};

map_server::map_server(const map_server_config& config, map_site site) : impl_(std::make_unique<impl>(config)) {
  auto& s = *impl_;
  if (config.max_clients < 1 || config.queue_length < 1 || config.trail_length < 1) {
    raise("map page: max_clients, queue_length and trail_length must be >= 1");
  }
  nlohmann::json j{{"site", site.site}, {"area_min_m", site.area_min_m}, {"area_max_m", site.area_max_m}};
  j["aps"] = nlohmann::json::array();
  for (const auto& ap : site.aps) {
    j["aps"].push_back({{"name", ap.name}, {"position_m", ap.position_m ? nlohmann::json(*ap.position_m) : nlohmann::json(nullptr)}});
  }
  s.site_json = j.dump();

  s.server.Get("/", [&s](const httplib::Request&, httplib::Response& res) {
    // The floor and the recent positions written into the page: drawn as it loads. Copied under
    // the lock, the page built outside it (push() on the service's loop waits for the lock).
    std::vector<std::string> copied;
    {
      std::lock_guard lock(s.mutex);
      for (const auto& [device, trail] : s.trails) copied.insert(copied.end(), trail.begin(), trail.end());
    }
    std::string recent = "[";
    for (const auto& p : copied) recent += (recent.size() > 1 ? "," : "") + p;
    recent += "]";
    std::string page = map_page_html();
    for (const auto& [mark, text] : {std::pair<std::string, std::string>{"/*SITE*/", script_safe(s.site_json)}, {"/*RECENT*/", script_safe(recent)}}) {
      const auto at = page.find(mark);
      const auto end = page.find(';', at);
      page.replace(at, end - at, text);
    }
    res.set_content(page, "text/html; charset=utf-8");
  });
  s.server.Get("/site", [&s](const httplib::Request&, httplib::Response& res) { res.set_content(s.site_json, "application/json"); });
  s.server.Get("/events", [&s](const httplib::Request& req, httplib::Response& res) {
    // ?since=now: the page has the recent ones already. Any other value (or since given twice)
    // is a request this server cannot answer, not one for everything.
    if (req.has_param("since") && (req.get_param_value_count("since") != 1 || req.get_param_value("since") != "now")) {
      res.status = 400;
      res.set_content("/events takes since=now (only new positions) or no parameter (the recent ones first)\n", "text/plain");
      return;
    }
    const bool only_new = req.has_param("since");
    auto mine = std::make_shared<stream>();
    {
      std::lock_guard lock(s.mutex);
      if (s.streams.size() >= static_cast<std::size_t>(s.config.max_clients) || s.stopping) {
        res.status = 503;
        res.set_content("too many open map pages\n", "text/plain");
        return;
      }
      if (!only_new) {  // the most recent positions, at most a queue's worth
        for (const auto& [device, trail] : s.trails) mine->queue.insert(mine->queue.end(), trail.begin(), trail.end());
        while (mine->queue.size() > static_cast<std::size_t>(s.config.queue_length)) mine->queue.pop_front();
      }
      s.streams.insert(mine);
    }
    res.set_header("Cache-Control", "no-cache");
    res.set_chunked_content_provider(
        "text/event-stream",
        [&s, mine](std::size_t, httplib::DataSink& sink) {
          std::deque<std::string> out;
          {
            std::unique_lock lock(s.mutex);
            s.changed.wait_for(lock, std::chrono::seconds(1), [&] { return !mine->queue.empty() || s.stopping; });
            if (s.stopping) return false;
            out.swap(mine->queue);
          }
          if (out.empty()) return sink.write(": idle\n\n", 8);  // a comment: finds closed pages
          std::string text;
          for (const auto& m : out) text += "data: " + m + "\n\n";
          return sink.write(text.data(), text.size());
        },
        [&s, mine](bool) {
          std::lock_guard lock(s.mutex);
          s.streams.erase(mine);
        });
  });
  // The page takes nothing: every other method is answered at once (bounded_http_server reads no
  // body, so a POST that never ends its body holds nothing).
  const httplib::Server::Handler not_allowed = [](const httplib::Request&, httplib::Response& res) {
    res.status = 405;
    res.set_header("Allow", "GET, HEAD");
    res.set_content("the map page only answers GET\n", "text/plain");
  };
  s.server.Post(".*", not_allowed).Put(".*", not_allowed).Patch(".*", not_allowed).Delete(".*", not_allowed);
  // The page ignores Range (bounded_http_server): say so, in place of the "Accept-Ranges: bytes"
  // cpp-httplib gives every HEAD answer.
  s.server.set_post_routing_handler([](const httplib::Request&, httplib::Response& res) {
    res.headers.erase("Accept-Ranges");
    res.set_header("Accept-Ranges", "none");
  });
  s.server.set_keep_alive_max_count(10);
  s.server.set_keep_alive_timeout(1);
  if (config.port == 0) {
    s.port = s.server.bind_to_any_port(config.host);
  } else {
    s.port = s.server.bind_to_port(config.host, config.port) ? config.port : -1;
  }
  if (s.port <= 0) raise("map page {}:{}: {}", config.host, config.port, bind_failure(config.host, config.port));
  s.thread = std::thread([&s] { s.server.listen_after_bind(); });
  // Serving before the constructor returns: httplib's stop() does nothing until then, and a
  // stop() that comes too early would leave the join in ~map_server waiting for ever.
  for (int i = 0; i < 500 && !s.server.is_running(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (!s.server.is_running()) {
    s.server.stop();
    s.thread.join();  // listen_after_bind returned (it never ran its loop)
    raise("map page {}:{}: the server did not start", config.host, config.port);
  }
}

map_server::~map_server() { stop(); }

int map_server::port() const { return impl_->port; }

void map_server::push(const std::string& device, const std::string& position_json) {
  auto& s = *impl_;
  {
    std::lock_guard lock(s.mutex);
    if (!s.trails.contains(device) && s.trails.size() >= max_trails) s.trails.erase(s.trails.begin());  // bounded
    auto& trail = s.trails[device];
    trail.push_back(position_json);
    if (trail.size() > static_cast<std::size_t>(s.config.trail_length)) trail.pop_front();
    for (const auto& st : s.streams) {
      if (st->queue.size() >= static_cast<std::size_t>(s.config.queue_length)) {
        st->queue.pop_front();
        ++s.dropped;
      }
      st->queue.push_back(position_json);
    }
  }
  s.changed.notify_all();
}

std::uint64_t map_server::dropped() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->dropped;
}

void map_server::stop() {
  auto& s = *impl_;
  {
    std::lock_guard lock(s.mutex);
    s.stopping = true;
  }
  s.changed.notify_all();
  s.server.begin_stopping();
  s.server.stop();
  if (s.thread.joinable()) s.thread.join();
}

}  // namespace csipos::live
