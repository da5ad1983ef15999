// SPDX-License-Identifier: MIT
// The latency probe of bench/run_live_latency.sh: sends Nexmon CSI frames over UDP to each AP's
// agent at a fixed packet rate (every AP's frames of one packet in one burst, as one
// transmission reaches every AP at once), subscribes to the site's positions, and measures each
// packet from its burst to its published position. Prints one JSON line.
//   bench_live_latency --port P --site S --rate 1000 --seconds 10 CAPTURE=HOST:PORT ...
// The captures (csipos export-nexmon) hold the same rows; packet k is row k mod rows, its
// sequence number rewritten to k mod 4096 so the packets are new to the system.
#include "csipos/core/error.h"
#include "csipos/capture/pcap_reader.h"
#include "csipos/live/mqtt_client.h"

#include <CLI/CLI.hpp>
#include <arpa/inet.h>
#include <fmt/format.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <mutex>
#include <thread>

namespace {

double steady_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

struct target {
  sockaddr_in address{};
  std::vector<std::vector<std::vector<std::uint8_t>>> packets;  // [row][frame] payloads
};

target load(const std::string& spec) {
  using namespace csipos;
  const auto eq = spec.find('='), colon = spec.rfind(':');
  if (eq == std::string::npos || colon == std::string::npos || colon < eq) raise("'{}': must be CAPTURE=HOST:PORT", spec);
  target t;
  t.address.sin_family = AF_INET;
  t.address.sin_port = htons(static_cast<std::uint16_t>(std::stoi(spec.substr(colon + 1))));
  if (inet_pton(AF_INET, spec.substr(eq + 1, colon - eq - 1).c_str(), &t.address.sin_addr) != 1) raise("'{}': bad address", spec);
  capture::pcap_reader pcap(spec.substr(0, eq));
  int last_sequence = -1;
  while (auto p = pcap.next()) {
    const auto udp = capture::udp_in_packet(pcap.link_type(), p->bytes);
    if (!udp || udp->payload.size() < 12) continue;
    const int sequence = (udp->payload[10] | udp->payload[11] << 8) >> 4;
    if (sequence != last_sequence) t.packets.emplace_back();
    last_sequence = sequence;
    t.packets.back().emplace_back(udp->payload.begin(), udp->payload.end());
  }
  if (t.packets.empty()) raise("'{}': no Nexmon frames", spec);
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  int port = 1883;
  double rate = 1000, seconds = 10, settle_s = 2;
  std::string site = "bench";
  std::vector<std::string> specs;
  CLI::App app("send Nexmon frames at a fixed rate; measure frames -> published position");
  app.add_option("--port", port, "MQTT broker port (127.0.0.1)");
  app.add_option("--site", site);
  app.add_option("--rate", rate, "packets per second (every AP hears each)");
  app.add_option("--seconds", seconds, "how long to send");
  app.add_option("--settle", settle_s, "seconds to wait for the last positions");
  app.add_option("targets", specs, "CAPTURE=HOST:PORT per AP")->required();
  CLI11_PARSE(app, argc, argv);
  try {
    using namespace csipos;
    std::vector<target> targets;
    for (const auto& s : specs) targets.push_back(load(s));
    const std::size_t rows = targets[0].packets.size();
    for (const auto& t : targets) {
      if (t.packets.size() != rows) raise("the captures hold {} and {} packets; export them from one dataset", rows, t.packets.size());
    }
    const auto total = static_cast<std::size_t>(rate * seconds);
    std::array<double, 4096> sent_at{};  // by sequence number: the latest burst's time
    std::vector<double> latency_s;
    latency_s.reserve(total);
    std::mutex m;
    std::size_t unmatched = 0;
    live::mqtt_config mc;
    mc.port = port;
    mc.client_id = "csipos-bench-latency";
    live::mqtt_client client(mc, [&](std::string_view, std::span<const std::uint8_t> payload) {
      const double now = steady_s();
      const std::string_view text(reinterpret_cast<const char*>(payload.data()), payload.size());
      const auto at = text.find("\"sequence\":");
      std::lock_guard lock(m);
      if (at == std::string_view::npos) return void(++unmatched);
      const int sequence = std::atoi(std::string(text.substr(at + 11, 6)).c_str());
      if (sequence < 0 || sequence > 4095 || sent_at[static_cast<std::size_t>(sequence)] == 0.0) return void(++unmatched);
      latency_s.push_back(now - sent_at[static_cast<std::size_t>(sequence)]);
    });
    client.connect();
    client.subscribe(fmt::format("csipos/v1/{}/positions/#", site), 1);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the subscription in place
    const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
    if (fd < 0) raise("cannot open a UDP socket");
    std::vector<std::uint8_t> frame;
    const double start = steady_s();
    double behind_s = 0.0;
    for (std::size_t k = 0; k < total; ++k) {
      const double due = start + static_cast<double>(k) / rate;
      // Sleep, never spin: the sender shares the 2 cores with the agents it measures.
      if (const double wait = due - steady_s(); wait > 0) std::this_thread::sleep_for(std::chrono::duration<double>(wait));
      behind_s = std::max(behind_s, steady_s() - due);
      const auto sequence = static_cast<std::uint16_t>(k % 4096);
      {
        std::lock_guard lock(m);
        sent_at[sequence] = steady_s();
      }
      for (auto& t : targets) {
        for (const auto& payload : t.packets[k % rows]) {
          frame = payload;
          const auto control = static_cast<std::uint16_t>(sequence << 4 | (frame[10] & 0xf));
          frame[10] = static_cast<std::uint8_t>(control & 0xff), frame[11] = static_cast<std::uint8_t>(control >> 8);
          ::sendto(fd, frame.data(), frame.size(), 0, reinterpret_cast<const sockaddr*>(&t.address), sizeof t.address);
        }
      }
    }
    const double sent_s = steady_s() - start;
    std::this_thread::sleep_for(std::chrono::duration<double>(settle_s));
    client.disconnect();
    ::close(fd);
    std::lock_guard lock(m);
    auto v = latency_s;
    std::sort(v.begin(), v.end());
    const auto q = [&](double p) { return v.empty() ? 0.0 : 1e3 * v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))]; };
    fmt::print("{{\"packets\": {}, \"aps\": {}, \"rate\": {:.1f}, \"send_s\": {:.3f}, \"sender_behind_ms\": {:.3f}, \"positions\": {}, "
               "\"unmatched\": {}, \"p50_ms\": {:.3f}, \"p90_ms\": {:.3f}, \"p99_ms\": {:.3f}, \"max_ms\": {:.3f}}}\n",
               total, targets.size(), static_cast<double>(total) / sent_s, sent_s, 1e3 * behind_s, v.size(), unmatched, q(0.5),
               q(0.9), q(0.99), v.empty() ? 0.0 : 1e3 * v.back());
  } catch (const std::exception& e) {
    fmt::print(stderr, "bench_live_latency: {}\n", e.what());
    return 1;
  }
}
