// SPDX-License-Identifier: MIT
// An MQTT 5 client for the live system (libmosquitto, linked privately): connect with user and
// password (and TLS when a CA file is given), a persistent session (the broker keeps the
// subscriptions and the QoS 1 messages queued while the client is away), reconnection by the
// network thread, publish from any thread, and messages delivered to a handler on that thread.
#pragma once

#include "csipos/core/fields.h"

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>
#include <string_view>
#include <type_traits>

namespace csipos::live {

struct mqtt_config {
  std::string host = "127.0.0.1";
  /// 1..65535 (8883 is MQTT over TLS by convention).
  int port = 1883;
  /// The session's name at the broker: a persistent session needs the same id on every start.
  std::string client_id;
  std::string username;
  /// A file whose first line is the password (never the password itself on a command line).
  std::string password_file;
  /// TLS: the CA certificate that signed the broker's (empty: plain TCP).
  std::string tls_ca_file;
  /// Seconds between keep-alive pings, 5..3600.
  int keepalive_s = 30;
  /// Seconds to wait for the first connection before giving up (a refused one is tried again
  /// meanwhile), > 0 and at most a day.
  double connect_timeout_s = 10.0;
};

template <typename Visitor, typename Config>
  requires std::is_same_v<std::remove_const_t<Config>, mqtt_config>
void visit_fields(Visitor& v, Config& c) {
  v.field("host", c.host, {.flag = "--host", .help = "MQTT broker host"});
  v.field("port", c.port, {.flag = "--port", .help = "MQTT broker port", .min = 1, .max = 65535});
  v.field("client_id", c.client_id, {.flag = "--client-id", .help = "MQTT session name (default: derived from the role)"});
  v.field("username", c.username, {.flag = "--username", .help = "MQTT user"});
  v.field("password_file", c.password_file, {.flag = "--password-file", .help = "file holding the MQTT password (first line)"});
  v.field("tls_ca_file", c.tls_ca_file, {.flag = "--tls-ca", .help = "CA certificate: connect with TLS"});
  v.field("keepalive_s", c.keepalive_s, {.flag = "--keepalive", .help = "MQTT keep-alive [s]", .min = 5, .max = 3600});
  v.field("connect_timeout_s", c.connect_timeout_s,
          {.flag = "--connect-timeout", .help = "give up when the broker does not answer in this long [s]", .min = 0.0, .max = 86400.0,
           .min_open = true});
}

void validate(const mqtt_config& config);

class mqtt_client {
 public:
  /// Called on the network thread for every message; must not block for long.
  using message_handler = std::function<void(std::string_view topic, std::span<const std::uint8_t> payload)>;
  /// What the connection handler is told.
  enum class event { connected, lost, subscription_refused };
  /// Called on the network thread when the connection is back (connected, empty reason) or lost
  /// (lost, the reason), and when the broker refuses a subscription.
  using connection_handler = std::function<void(event what, std::string_view reason)>;

  mqtt_client(const mqtt_config& config, message_handler on_message, connection_handler on_connection = {});
  ~mqtt_client();
  mqtt_client(const mqtt_client&) = delete;
  mqtt_client& operator=(const mqtt_client&) = delete;

  /// Connects and starts the network thread; throws csipos::error "mqtt <host>:<port>: <reason>"
  /// (refused for all of connect_timeout_s, not authorised, unreachable, timed out). A broker
  /// that refuses the TCP connection is tried again every 0.1 s until connect_timeout_s: one
  /// starting a moment before is not listening yet.
  void connect();
  /// Subscribes (also after every reconnection); `filter` may be a shared subscription
  /// "$share/<group>/<filter>" (MQTT 5): the broker then splits the messages between the group.
  void subscribe(const std::string& filter, int qos);
  /// Queues a message; thread-safe. Throws csipos::error when the client cannot queue it.
  void publish(const std::string& topic, std::span<const std::uint8_t> payload, int qos, bool retain = false);
  /// QoS > 0 messages published and not yet acknowledged by the broker.
  std::size_t in_flight() const;
  /// What the caller should tell the user (a password file others may read).
  const std::vector<std::string>& warnings() const;
  /// QoS > 0 messages the broker acknowledged with a refusal (reason >= 0x80, e.g. its ACL).
  std::uint64_t refused_publishes() const;
  /// Handler calls that threw (caught on the network thread, counted).
  std::uint64_t handler_failures() const;
  /// Waits up to timeout_s for in_flight() to reach 0; returns whether it did.
  bool drain(double timeout_s);
  /// Disconnects cleanly and stops the network thread (also done by the destructor).
  void disconnect();

 private:
  struct impl;
  std::unique_ptr<impl> impl_;
};

}  // namespace csipos::live
