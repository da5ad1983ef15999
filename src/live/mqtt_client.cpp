// SPDX-License-Identifier: MIT
#include "csipos/live/mqtt_client.h"

#include "csipos/core/error.h"

#include <mosquitto.h>
#include <mqtt_protocol.h>
#include <sys/stat.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <mutex>
#include <optional>
#include <set>
#include <string_view>
#include <thread>
#include <vector>

namespace csipos::live {

void validate(const mqtt_config& config) {
  field_validator v("mqtt_config");
  visit_fields(v, config);
  // A password goes with a user: without one libmosquitto sends neither, and the broker's
  // "not authorised" would not say which was missing.
  if (!config.password_file.empty() && config.username.empty()) {
    raise("mqtt_config::password_file = '{}' without a username; give the user too (--username)", config.password_file);
  }
}

namespace {

std::once_flag library_ready;

// The password file's first line; a file others may read gets a warning, as ssh gives for a key.
std::string read_password(const std::string& path, std::vector<std::string>& warnings) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) raise("cannot read the MQTT password from '{}': it is a directory", path);
  std::ifstream in(path);
  if (!in) raise("cannot read the MQTT password from '{}': {}", path, std::strerror(errno));
  std::string line;
  if (!std::getline(in, line)) raise("cannot read the MQTT password from '{}': the file is empty", path);
  if (!line.empty() && line.back() == '\r') line.pop_back();
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && (st.st_mode & 0077) != 0) {
    warnings.push_back(fmt::format("warning: the password file '{}' is readable by others (mode {:04o}); chmod 600 it", path,
                                   st.st_mode & 07777));
  }
  return line;
}

// The broker's answer to a connection (MQTT 5 reason codes, or libmosquitto's own errors).
std::string connect_reason(int rc) {
  if (rc == MQTT_RC_NOT_AUTHORIZED || rc == MQTT_RC_BAD_USERNAME_OR_PASSWORD) return "not authorised (user or password refused)";
  const char* text = mosquitto_reason_string(rc);
  return text ? text : fmt::format("reason code {}", rc);
}

// The connection closed before the broker answered (e.g. a TLS or protocol mismatch).
constexpr int closed_before_answer = 0x10000;
// A connection closed sooner than this after it opened counts as short-lived (on_disconnect).
constexpr std::chrono::seconds short_connection{3};
// Between tries of a refused TCP connection at start [s].
constexpr double refused_retry_s = 0.1;

}  // namespace

struct mqtt_client::impl {
  mqtt_config config;
  message_handler on_message;
  connection_handler on_connection;
  mosquitto* mosq = nullptr;
  bool loop_running = false;

  mutable std::mutex mutex;
  std::condition_variable changed;
  std::optional<int> connect_rc;  // the last CONNACK's reason (0: accepted)
  bool connected_once = false;     // a refusal before that is connect()'s error, not a lost connection
  // When the connection last came up, and how many in a row were closed soon after: a broker
  // that hands the session to another client of the same id (mosquitto does) just closes this one.
  std::chrono::steady_clock::time_point connected_at{};
  int short_lived = 0;
  std::vector<std::string> warnings;
  std::vector<std::pair<std::string, int>> subscriptions;
  std::set<int> pending;  // QoS > 0 message ids not yet acknowledged
  std::uint64_t refused_publishes = 0, handler_failures = 0;
  // libmosquitto's last error log line (a TLS failure says why only there). Its own lock:
  // libmosquitto calls the log callback holding its log lock, and publish() logs while this
  // class's mutex is held, so taking `mutex` here would invert the order.
  std::mutex error_mutex;
  std::string last_error;
  // The TLS handshake failed (the log line says why): the broker's certificate, or TLS against a
  // plain port, does not change by trying again. Set without `mutex` (see above), so connect()
  // looks at it between slices of its wait.
  std::atomic<bool> tls_failed{false};

  ~impl() {
    if (mosq) mosquitto_destroy(mosq);
  }
  static impl& of(void* obj) { return *static_cast<impl*>(obj); }
  // The handlers run on libmosquitto's thread inside its C frames: nothing may unwind out.
  template <typename F>
  void guarded(F&& f) noexcept {
    try {
      f();
    } catch (...) {
      std::lock_guard lock(mutex);
      ++handler_failures;
    }
  }

  static void on_connect(mosquitto* m, void* obj, int rc, int, const mosquitto_property*) {
    auto& s = of(obj);
    std::vector<std::pair<std::string, int>> subs;
    bool first_refusal = false;
    {
      std::lock_guard lock(s.mutex);
      s.connect_rc = rc;
      if (rc == 0) subs = s.subscriptions;
      first_refusal = rc != 0 && !s.connected_once;
      if (rc == 0) s.connected_once = true;
      if (rc == 0) s.connected_at = std::chrono::steady_clock::now();
    }
    // Again after every reconnection: a broker that lost the session state has none.
    for (const auto& [filter, qos] : subs) mosquitto_subscribe_v5(m, nullptr, filter.c_str(), qos, 0, nullptr);
    s.changed.notify_all();
    if (s.on_connection && !first_refusal) {
      s.guarded([&] { s.on_connection(rc == 0 ? event::connected : event::lost, rc == 0 ? std::string() : connect_reason(rc)); });
    }
  }
  static void on_disconnect(mosquitto*, void* obj, int rc, const mosquitto_property*) {
    auto& s = of(obj);
    bool was_connected = false;
    int short_lived = 0;
    {
      std::lock_guard lock(s.mutex);
      if (!s.connect_rc) s.connect_rc = closed_before_answer;
      was_connected = s.connected_once;
      const bool brief = std::chrono::steady_clock::now() - s.connected_at < short_connection;
      s.short_lived = rc != 0 && brief ? s.short_lived + 1 : 0;
      short_lived = s.short_lived;
    }
    s.changed.notify_all();
    // Before the first connection, a closed one is connect()'s error to report, not a loss.
    if (s.on_connection && rc != 0 && was_connected) {
      auto why = fmt::format("connection lost ({})", mosquitto_strerror(rc));
      if (short_lived >= 2) {
        why += fmt::format("; the broker closes it each time soon after it opens: is another client connected as '{}'? "
                           "Each instance needs its own --client-id", s.config.client_id);
      }
      s.guarded([&] { s.on_connection(event::lost, why); });
    }
  }
  static void on_log(mosquitto*, void* obj, int level, const char* text) {
    if (level != MOSQ_LOG_ERR || text == nullptr) return;
    auto& s = of(obj);
    std::lock_guard lock(s.error_mutex);
    s.last_error = text;
    if (std::string_view(text).starts_with("OpenSSL Error")) s.tls_failed = true;
  }
  static void on_publish(mosquitto*, void* obj, int mid, int reason, const mosquitto_property*) {
    auto& s = of(obj);
    {
      std::lock_guard lock(s.mutex);
      // QoS 0 ids were never pending; a reason >= 0x80 is the broker refusing (e.g. its ACL).
      if (s.pending.erase(mid) > 0 && reason >= 0x80) ++s.refused_publishes;
    }
    s.changed.notify_all();
  }
  static void on_subscribe(mosquitto*, void* obj, int, int count, const int* granted, const mosquitto_property*) {
    auto& s = of(obj);
    for (int i = 0; i < count; ++i) {
      if (granted[i] >= 0x80 && s.on_connection) {
        s.guarded([&] { s.on_connection(event::subscription_refused, "the broker refused the subscription (its ACL?)"); });
      }
    }
  }
  static void on_message_cb(mosquitto*, void* obj, const mosquitto_message* msg, const mosquitto_property*) {
    auto& s = of(obj);
    if (!s.on_message || msg->topic == nullptr) return;
    s.guarded([&] {
      s.on_message(msg->topic, {static_cast<const std::uint8_t*>(msg->payload), static_cast<std::size_t>(msg->payloadlen)});
    });
  }
};

mqtt_client::mqtt_client(const mqtt_config& config, message_handler on_message, connection_handler on_connection)
    : impl_(std::make_unique<impl>()) {
  validate(config);
  if (config.client_id.empty()) raise("mqtt_config::client_id is empty; a persistent session needs a name");
  std::call_once(library_ready, [] { mosquitto_lib_init(); });
  auto& s = *impl_;
  s.config = config;
  s.on_message = std::move(on_message);
  s.on_connection = std::move(on_connection);
  s.mosq = mosquitto_new(config.client_id.c_str(), false, &s);  // false: keep the session
  if (!s.mosq) raise("mqtt: cannot create a client ({})", mosquitto_strerror(errno));
  mosquitto_int_option(s.mosq, MOSQ_OPT_PROTOCOL_VERSION, MQTT_PROTOCOL_V5);
  // Nagle's algorithm off: a report or a position is a small message that should leave now,
  // not wait (up to 40 ms, with the peer's delayed ACK) to be merged with the next.
  mosquitto_int_option(s.mosq, MOSQ_OPT_TCP_NODELAY, 1);
  mosquitto_connect_v5_callback_set(s.mosq, impl::on_connect);
  mosquitto_disconnect_v5_callback_set(s.mosq, impl::on_disconnect);
  mosquitto_publish_v5_callback_set(s.mosq, impl::on_publish);
  mosquitto_message_v5_callback_set(s.mosq, impl::on_message_cb);
  mosquitto_subscribe_v5_callback_set(s.mosq, impl::on_subscribe);
  mosquitto_log_callback_set(s.mosq, impl::on_log);
  mosquitto_reconnect_delay_set(s.mosq, 1, 8, true);
  if (!config.username.empty()) {
    const std::string password = config.password_file.empty() ? std::string() : read_password(config.password_file, s.warnings);
    if (const int rc = mosquitto_username_pw_set(s.mosq, config.username.c_str(), config.password_file.empty() ? nullptr : password.c_str());
        rc != MOSQ_ERR_SUCCESS) {
      raise("mqtt: cannot set the user: {}", mosquitto_strerror(rc));
    }
  }
  if (!config.tls_ca_file.empty()) {
    // libmosquitto says only "invalid function arguments" for a CA file it cannot open.
    std::error_code ec;
    if (std::filesystem::is_directory(config.tls_ca_file, ec)) raise("mqtt: cannot use the CA file '{}': it is a directory", config.tls_ca_file);
    std::ifstream ca(config.tls_ca_file);
    if (!ca) raise("mqtt: cannot use the CA file '{}': {}", config.tls_ca_file, std::strerror(errno));
    // OpenSSL would say "no certificate or crl found" at the handshake, as if the broker were wrong.
    const std::string text((std::istreambuf_iterator<char>(ca)), std::istreambuf_iterator<char>());
    if (text.find("-----BEGIN CERTIFICATE-----") == std::string::npos) {
      raise("mqtt: cannot use the CA file '{}': it holds no PEM certificate (-----BEGIN CERTIFICATE-----)", config.tls_ca_file);
    }
    if (const int rc = mosquitto_tls_set(s.mosq, config.tls_ca_file.c_str(), nullptr, nullptr, nullptr, nullptr); rc != MOSQ_ERR_SUCCESS) {
      raise("mqtt: cannot use the CA file '{}': {}", config.tls_ca_file, mosquitto_strerror(rc));
    }
  }
}

mqtt_client::~mqtt_client() { disconnect(); }

void mqtt_client::connect() {
  auto& s = *impl_;
  const auto where = fmt::format("mqtt {}:{}", s.config.host, s.config.port);
  mosquitto_property* props = nullptr;
  // MQTT 5: the broker keeps the session (subscriptions, queued QoS 1 messages) for an hour.
  mosquitto_property_add_int32(&props, MQTT_PROP_SESSION_EXPIRY_INTERVAL, 3600);
  // The TCP connection here; the broker's CONNACK arrives on the network thread. A refused
  // connection is tried again until connect_timeout_s: a broker started a moment before (as
  // `mosquitto &` before the service, or by its init system) is not listening yet. Any other
  // error (an unknown host, an unreachable network) fails at once.
  const auto start = std::chrono::steady_clock::now();
  int rc = MOSQ_ERR_SUCCESS, saved_errno = 0;
  for (;;) {
    rc = mosquitto_connect_bind_v5(s.mosq, s.config.host.c_str(), s.config.port, s.config.keepalive_s, nullptr, props);
    saved_errno = errno;
    const double waited_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (rc != MOSQ_ERR_ERRNO || saved_errno != ECONNREFUSED || waited_s + refused_retry_s > s.config.connect_timeout_s) break;
    std::this_thread::sleep_for(std::chrono::duration<double>(refused_retry_s));
  }
  mosquitto_property_free_all(&props);
  if (rc == MOSQ_ERR_ERRNO && saved_errno == ECONNREFUSED) {
    raise("{}: {} for {:g} s (--connect-timeout; is the broker running?)", where, std::strerror(saved_errno), s.config.connect_timeout_s);
  }
  if (rc == MOSQ_ERR_ERRNO) raise("{}: {}", where, std::strerror(saved_errno));
  if (rc != MOSQ_ERR_SUCCESS) {
    std::lock_guard error_lock(s.error_mutex);  // a TLS handshake that failed says why in the log only
    raise("{}: {}{}", where, mosquitto_strerror(rc), s.last_error.empty() ? "" : " (" + s.last_error + ")");
  }
  if (const int lr = mosquitto_loop_start(s.mosq); lr != MOSQ_ERR_SUCCESS) raise("{}: cannot start the network thread: {}", where, mosquitto_strerror(lr));
  s.loop_running = true;
  std::unique_lock lock(s.mutex);
  bool answered = false;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::duration<double>(s.config.connect_timeout_s);
  while (!answered && !s.tls_failed && std::chrono::steady_clock::now() < give_up) {
    answered = s.changed.wait_for(lock, std::chrono::milliseconds(100), [&] { return s.connect_rc.has_value(); });
  }
  const int answer = s.connect_rc.value_or(0);
  lock.unlock();
  std::string last_error;
  {
    std::lock_guard error_lock(s.error_mutex);
    last_error = s.last_error;
  }
  if (!answered || answer != 0) {
    disconnect();
    if (!answered && s.tls_failed) raise("{}: the TLS handshake failed: {}", where, last_error);
    if (!answered && !last_error.empty()) raise("{}: no answer within {} s: {}", where, s.config.connect_timeout_s, last_error);
    if (!answered) raise("{}: no answer within {} s (is a broker listening there?)", where, s.config.connect_timeout_s);
    if (answer == closed_before_answer) {
      raise("{}: the connection closed before the broker answered ({})", where, last_error.empty() ? "TLS or protocol mismatch?" : last_error);
    }
    raise("{}: {}", where, connect_reason(answer));
  }
}

void mqtt_client::subscribe(const std::string& filter, int qos) {
  auto& s = *impl_;
  {
    std::lock_guard lock(s.mutex);
    s.subscriptions.emplace_back(filter, qos);
  }
  if (const int rc = mosquitto_subscribe_v5(s.mosq, nullptr, filter.c_str(), qos, 0, nullptr); rc != MOSQ_ERR_SUCCESS && rc != MOSQ_ERR_NO_CONN) {
    raise("mqtt: cannot subscribe to '{}': {}", filter, mosquitto_strerror(rc));
  }
}

void mqtt_client::publish(const std::string& topic, std::span<const std::uint8_t> payload, int qos, bool retain) {
  auto& s = *impl_;
  int mid = 0;
  // Held across the call, so the acknowledgement (on the network thread) finds the id pending.
  // libmosquitto calls no callback that takes this lock from inside publish (its log callback,
  // which it may call, takes error_mutex only).
  std::lock_guard lock(s.mutex);
  const int rc = mosquitto_publish_v5(s.mosq, &mid, topic.c_str(), static_cast<int>(payload.size()), payload.data(), qos, retain, nullptr);
  // Not connected: libmosquitto keeps QoS > 0 messages and sends them after reconnecting.
  if (rc != MOSQ_ERR_SUCCESS && !(rc == MOSQ_ERR_NO_CONN && qos > 0)) raise("mqtt: cannot publish to '{}': {}", topic, mosquitto_strerror(rc));
  if (qos > 0) s.pending.insert(mid);
}

const std::vector<std::string>& mqtt_client::warnings() const { return impl_->warnings; }

std::uint64_t mqtt_client::refused_publishes() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->refused_publishes;
}

std::uint64_t mqtt_client::handler_failures() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->handler_failures;
}

std::size_t mqtt_client::in_flight() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->pending.size();
}

bool mqtt_client::drain(double timeout_s) {
  auto& s = *impl_;
  std::unique_lock lock(s.mutex);
  return s.changed.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return s.pending.empty(); });
}

void mqtt_client::disconnect() {
  auto& s = *impl_;
  if (!s.loop_running) return;
  mosquitto_disconnect_v5(s.mosq, MQTT_RC_NORMAL_DISCONNECTION, nullptr);
  mosquitto_loop_stop(s.mosq, false);
  s.loop_running = false;
}

}  // namespace csipos::live
