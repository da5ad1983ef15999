// SPDX-License-Identifier: MIT
// The load generator of bench/run_live_bench.sh: publishes a file of MQTT messages (records of
// u16 topic length, topic, u32 payload length, payload; written by the script) as fast as the
// client and broker take them, QoS 1, then waits for every acknowledgement. Prints one JSON line.
//   bench_live_publish --port P --messages FILE [--client-id ID]
#include "csipos/core/error.h"
#include "csipos/capture/csi_capture.h"
#include "csipos/io/text_file.h"
#include "csipos/live/mqtt_client.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <chrono>
#include <thread>
#include <cstring>

int main(int argc, char** argv) {
  int port = 1883;
  std::string messages, client_id = "csipos-bench-publisher";
  CLI::App app("publish a file of MQTT messages, QoS 1");
  app.add_option("--port", port);
  app.add_option("--messages", messages)->required();
  app.add_option("--client-id", client_id);
  CLI11_PARSE(app, argc, argv);
  try {
    using namespace csipos;
    const auto bytes = io::read_file_bytes(messages);
    struct message {
      std::string topic;
      std::span<const std::uint8_t> payload;
    };
    std::vector<message> list;
    for (std::size_t at = 0; at < bytes.size();) {
      std::uint16_t tl = 0;
      std::uint32_t pl = 0;
      if (bytes.size() - at < 2) raise("'{}': truncated at byte {}", messages, at);
      std::memcpy(&tl, bytes.data() + at, 2);
      if (bytes.size() - at - 2 < tl + 4u) raise("'{}': truncated at byte {}", messages, at);
      std::string topic(reinterpret_cast<const char*>(bytes.data() + at + 2), tl);
      std::memcpy(&pl, bytes.data() + at + 2 + tl, 4);
      if (bytes.size() - at - 6 - tl < pl) raise("'{}': truncated at byte {}", messages, at);
      list.push_back({std::move(topic), std::span<const std::uint8_t>(bytes.data() + at + 6 + tl, pl)});
      at += 6u + tl + pl;
    }
    live::mqtt_config config;
    config.port = port;
    config.client_id = client_id;
    live::mqtt_client client(config, {});
    client.connect();
    const auto t0 = std::chrono::steady_clock::now();
    for (const auto& m : list) {
      // Bounded in flight: libmosquitto queues without limit, which would only move the wait.
      while (client.in_flight() > 2000) std::this_thread::sleep_for(std::chrono::microseconds(50));
      client.publish(m.topic, m.payload, 1);
    }
    const bool done = client.drain(60.0);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    client.disconnect();
    if (!done) raise("{} messages not acknowledged within 60 s", client.in_flight());
    fmt::print("{{\"messages\": {}, \"seconds\": {:.4f}, \"messages_per_s\": {:.0f}}}\n", list.size(), s,
               static_cast<double>(list.size()) / s);
  } catch (const std::exception& e) {
    fmt::print(stderr, "bench_live_publish: {}\n", e.what());
    return 1;
  }
  return 0;
}
