// SPDX-License-Identifier: MIT
// csipos agent --site S --ap NAME --model tx0.ckpt [--model tx1.ckpt ...]
//              [--listen 0.0.0.0:5500 | --replay ap.pcap [--rate 1.0]] [--maps] [MQTT options]
// One AP of the live system: its Nexmon CSI frames (UDP from nexmon_csi, or a
// capture replayed) grouped into packets (io/nexmon_grouper.h), each packet through the AP's
// per-TX networks in their Torch-free form (model/locator.h), and one report per packet and
// device published to csipos/v1/<site>/reports/<ap>/<device> (QoS 1, live/report_message.h):
// the device is its MAC address as 12 lowercase hex digits. SIGTERM or SIGINT (and the end of a
// replay) waits for the broker's acknowledgements and exits 0. Runs in csipos-live, without
// LibTorch: it reads its networks' inference form from the checkpoints (model/inference_model.h).
#include "commands.h"
#include "field_options.h"
#include "csipos/core/error.h"
#include "csipos/core/stop_request.h"
#include "csipos/core/fnv1a.h"
#include "csipos/core/heap_policy.h"
#include "csipos/io/text_file.h"
#include "csipos/capture/csi_capture.h"
#include "csipos/capture/nexmon_grouper.h"
#include "csipos/capture/nexmon_import.h"
#include "csipos/capture/pcap_reader.h"
#include "csipos/live/mqtt_client.h"
#include "csipos/live/report_message.h"
#include "csipos/model/inference_model.h"
#include "csipos/model/locator.h"

#include <arpa/inet.h>
#include <fmt/format.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <map>
#include <set>
#include <thread>

namespace csipos::app {
namespace {

/// What an agent does besides its MQTT connection (mqtt_config).
struct agent_config {
  /// The site and this AP's name in the topics (live::valid_name).
  std::string site, ap;
  /// Live input: the UDP address nexmon_csi sends to, "HOST:PORT".
  std::string listen = "0.0.0.0:5500";
  /// Replay input instead: a pcap of the frames, at `rate` times its recorded speed (0: as fast
  /// as the agent can).
  std::string replay;
  double rate = 1.0;
  /// UDP destination port of the frames in a replayed capture.
  int udp_port = 5500;
  /// The chip's number format (io/nexmon.h).
  std::string chip = "4366c0";
  bool q_before_i = false;
  /// Transmitters to report (MAC addresses); empty: every one heard.
  std::vector<std::string> devices;
  /// A packet whose (core, stream) frames are not all in after this long is dropped [s].
  double max_frame_age_s = 0.05;
  /// Send each network's map too (K floats per TX: larger messages).
  bool maps = false;
  /// Threads for features and networks.
  int threads = 1;
  /// Packets that have arrived while the last batch was computed go through the networks
  /// together, at most this many.
  int max_batch = 32;
  /// Inference weights: f32 or f16 (nn/dense_network.h).
  std::string precision = "f32";
  /// Reports waiting for the broker's acknowledgement at most (an outage queues them); beyond
  /// it new reports are dropped and counted, so an outage cannot exhaust the memory.
  int max_queued = 100000;
  /// Exit after this long without a frame, once frames came [s] (0: run until SIGTERM).
  double idle_exit_s = 0.0;
};

template <typename Visitor, typename Config>
  requires std::is_same_v<std::remove_const_t<Config>, agent_config>
void visit_fields(Visitor& v, Config& c) {
  v.field("listen", c.listen, {.flag = "--listen", .help = "UDP address of the CSI frames (HOST:PORT)"});
  v.field("replay", c.replay, {.flag = "--replay", .help = "read the frames from this capture instead (pcap)"});
  v.field("rate", c.rate, {.flag = "--rate", .help = "--replay: times the recorded speed (0: as fast as possible)", .min = 0.0});
  v.field("udp_port", c.udp_port, {.flag = "--udp-port", .help = "--replay: UDP port of the CSI frames", .min = 1, .max = 65535});
  v.field("chip", c.chip, {.flag = "--chip", .help = "Nexmon chip: 4339, 43455c0, 4358 or 4366c0"});
  v.field("q_before_i", c.q_before_i, {.flag = "--q-before-i", .help = "int16 Q before I (43455c0 firmware before mid-2020)"});
  v.field("devices", c.devices, {.flag = "--device", .help = "report only this transmitter (MAC; repeat)"});
  v.field("max_frame_age_s", c.max_frame_age_s,
          {.flag = "--max-frame-age", .help = "drop a packet still missing frames after this long [s]", .min = 0.0, .min_open = true});
  v.field("maps", c.maps, {.flag = "--maps", .help = "send each network's probability map too"});
  v.field("threads", c.threads, {.flag = "--threads", .help = "threads for features and networks", .min = 1, .max = 64});
  v.field("max_batch", c.max_batch, {.flag = "--max-batch", .help = "packets waiting share one pass, at most this many", .min = 1, .max = 4096});
  v.field("max_queued", c.max_queued,
          {.flag = "--max-queued", .help = "reports awaiting the broker at most (more are dropped, counted)", .min = 1});
  v.field("precision", c.precision, {.flag = "--precision", .help = "inference weights: f32 or f16"});
  v.field("idle_exit_s", c.idle_exit_s, {.flag = "--idle-exit", .help = "exit this long after the last frame [s] (0: never)", .min = 0.0});
}

double steady_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
double epoch_s() { return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count(); }

std::string device_name(const std::array<std::uint8_t, 6>& mac) {
  return fmt::format("{:02x}{:02x}{:02x}{:02x}{:02x}{:02x}", mac[0], mac[1], mac[2], mac[3], mac[4], mac[5]);
}

// FNV-1a over the checkpoints' bytes, in order: the reports' model id, so the service (and a
// log) can tell which models produced them.
std::uint64_t models_id(const std::vector<std::string>& files) {
  std::uint64_t h = fnv1a_offset;
  for (const auto& f : files) h = fnv1a(io::read_file_bytes(f), h);
  return h;
}

// The rows the agent's networks read: one AP - this one - on the models' OFDM grid and antennas.
// The networks were trained on one AP of a several-AP dataset; run() points them at AP 0 of
// these rows, so no other AP's CSI is kept or copied.
io::dataset_header one_ap_header(const std::vector<model::inference_model>& models, const std::vector<std::string>& files) {
  const auto& m0 = models.front();
  for (std::size_t k = 0; k < models.size(); ++k) {
    const auto& m = models[k];
    if (!m.spec.input.ap) raise("agent: '{}' stacks every AP's features; an agent runs one AP's networks", files[k]);
    if (*m.spec.input.ap != *m0.spec.input.ap || m.num_subcarriers != m0.num_subcarriers ||
        m.used_subcarriers != m0.used_subcarriers || m.num_rx != m0.num_rx || m.num_tx != m0.num_tx ||
        m.grid.num_dims != m0.grid.num_dims) {
      raise("agent: '{}' (AP {}, W = {}, {} x {} antennas) and '{}' (AP {}, W = {}, {} x {}) are not networks of one AP", files[0],
            *m0.spec.input.ap + 1, m0.num_subcarriers, m0.num_rx, m0.num_tx, files[k], *m.spec.input.ap + 1, m.num_subcarriers,
            m.num_rx, m.num_tx);
    }
  }
  io::dataset_header h;
  h.numerology = vht_numerology(m0.num_subcarriers * 312.5e3);
  h.numerology.used_subcarriers = m0.used_subcarriers;
  h.num_dims = m0.grid.num_dims;
  h.aps = {io::ap_info{.name = "this", .num_rx = m0.num_rx, .num_tx = m0.num_tx, .position_m = {}}};
  return h;
}

// Where the frames come from: a UDP socket, or a capture replayed on the recorded clock.
class frame_source {
 public:
  struct frame {
    std::span<const std::uint8_t> payload;
    double time_s = 0.0;  // capture time: the pcap's, or arrival (seconds since the epoch)
  };
  explicit frame_source(const agent_config& c) : config_(c) {
    if (!c.replay.empty()) {
      pcap_.emplace(c.replay);
      return;
    }
    const auto colon = c.listen.rfind(':');
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    int port = 0;
    try {
      std::size_t used = 0;
      port = colon == std::string::npos ? -1 : std::stoi(c.listen.substr(colon + 1), &used);
      if (used != c.listen.size() - colon - 1) port = -1;
    } catch (const std::exception&) {
      port = -1;
    }
    if (port < 1 || port > 65535 || inet_pton(AF_INET, c.listen.substr(0, colon).c_str(), &addr.sin_addr) != 1) {
      usage("--listen '{}': must be IPV4-ADDRESS:PORT, e.g. 0.0.0.0:5500", c.listen);
    }
    addr.sin_port = htons(static_cast<std::uint16_t>(port));
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) raise("agent: cannot open a UDP socket: {}", std::strerror(errno));
    // No SO_REUSEADDR: a second agent on the port must fail, not share the frames.
    const int one = 1, buffer = 8 << 20;
    ::setsockopt(fd_, SOL_SOCKET, SO_BROADCAST, &one, sizeof one);
    // Room for the frames that come while a batch is computed: 8 MiB, past net.core.rmem_max
    // when allowed (SO_RCVBUFFORCE, root); the size granted is reported.
    if (::setsockopt(fd_, SOL_SOCKET, SO_RCVBUFFORCE, &buffer, sizeof buffer) != 0) {
      ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &buffer, sizeof buffer);
    }
    socklen_t size = sizeof receive_buffer_;
    ::getsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer_, &size);
    // The kernel's receive time of each datagram, not the time the agent got to it.
    ::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one);
    if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
      const int e = errno;
      ::close(fd_);
      raise("agent: cannot listen on UDP {}: {}", c.listen, std::strerror(e));
    }
    buffer_.resize(65536);
  }
  ~frame_source() {
    if (fd_ >= 0) ::close(fd_);
  }
  frame_source(const frame_source&) = delete;
  frame_source& operator=(const frame_source&) = delete;

  /// The next frame; nullopt when none came (live) or none is due (replay) within timeout_s,
  /// or the capture ended (then ended() is true). The payload is valid until the next call.
  std::optional<frame> next(double timeout_s) {
    if (pcap_) return next_replayed(timeout_s);
    pollfd p{.fd = fd_, .events = POLLIN, .revents = 0};
    if (::poll(&p, 1, static_cast<int>(timeout_s * 1000)) <= 0) return std::nullopt;
    iovec io{.iov_base = buffer_.data(), .iov_len = buffer_.size()};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec))];
    msghdr msg{};
    msg.msg_iov = &io;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    const auto got = ::recvmsg(fd_, &msg, 0);
    if (got < 0) return std::nullopt;
    double arrived = epoch_s();
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
        timespec t{};
        std::memcpy(&t, CMSG_DATA(c), sizeof t);
        arrived = static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
      }
    }
    return frame{std::span<const std::uint8_t>(buffer_.data(), static_cast<std::size_t>(got)), arrived};
  }
  bool ended() const { return ended_; }
  /// The UDP receive buffer the kernel granted [bytes] (0 for a replay).
  int receive_buffer() const { return receive_buffer_; }

 private:
  // The next frame once it is due on the recorded clock (scaled), waiting at most timeout_s.
  std::optional<frame> next_replayed(double timeout_s) {
    while (!pending_) {
      const auto packet = pcap_->next();
      if (!packet) {
        ended_ = true;
        return std::nullopt;
      }
      const auto udp = capture::udp_in_packet(pcap_->link_type(), packet->bytes);
      if (!udp || udp->destination_port != config_.udp_port) continue;
      pending_ = frame{udp->payload, packet->time_s};
    }
    if (config_.rate > 0) {
      if (!first_) first_ = std::pair{pending_->time_s, steady_s()};
      const double wait = first_->second + (pending_->time_s - first_->first) / config_.rate - steady_s();
      if (wait > timeout_s) {
        std::this_thread::sleep_for(std::chrono::duration<double>(timeout_s));
        return std::nullopt;
      }
      if (wait > 0) std::this_thread::sleep_for(std::chrono::duration<double>(wait));
    }
    return std::exchange(pending_, std::nullopt);
  }

  const agent_config& config_;
  std::optional<capture::pcap_reader> pcap_;
  std::optional<std::pair<double, double>> first_;  // (capture time, steady time) of the first frame
  std::optional<frame> pending_;                     // read from the capture, not yet due
  int fd_ = -1, receive_buffer_ = 0;
  std::vector<std::uint8_t> buffer_;
  bool ended_ = false;
};

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

void run(const agent_config& c, live::mqtt_config mqtt, const std::vector<std::string>& model_files) {
  use_reusable_heap();  // the allocator settings measured for batch-1 inference (core/heap_policy.h)
  if (!live::valid_name(c.site)) usage("--site '{}': 1..64 printable characters without '/', '+', '#' or spaces", c.site);
  if (!live::valid_name(c.ap)) usage("--ap '{}': 1..64 printable characters without '/', '+', '#' or spaces", c.ap);
  std::set<std::array<std::uint8_t, 6>> devices;
  for (const auto& d : c.devices) {
    try {
      devices.insert(capture::mac_from_string(d));
    } catch (const error& e) {
      usage("--device '{}': {}", d, e.what());
    }
  }
  capture::nexmon_options decode{.chip = capture::nexmon_chip::bcm4366c0, .q_before_i = c.q_before_i};
  try {
    decode.chip = capture::nexmon_chip_from_string(c.chip);
    nn::weight_precision_from_string(c.precision);
  } catch (const error& e) {
    usage("--chip '{}' / --precision '{}': {}", c.chip, c.precision, e.what());
  }

  std::vector<model::inference_model> models;  // their inference form: no LibTorch
  for (const auto& f : model_files) models.push_back(model::load_inference_model(f));
  const auto header = one_ap_header(models, model_files);
  const std::size_t ap = static_cast<std::size_t>(*models.front().spec.input.ap);  // in the training data
  for (auto& m : models) m.spec.input.ap = 0;  // the agent's rows hold this AP only
  const int num_rx = models.front().num_rx, num_tx = models.front().num_tx;
  std::vector<int> tx;  // each network's TX antenna in the report (all-TX networks: 0)
  for (const auto& m : models) tx.push_back(m.spec.input.tx.value_or(0));
  if (std::set<int>(tx.begin(), tx.end()).size() != tx.size()) {
    usage("--model: two networks of one TX antenna (each report carries one estimate per TX antenna)");
  }
  if (c.maps) {
    for (std::size_t b = 0; b < models.size(); ++b) {
      if (models[b].spec.network.output != nn::output_kind::probmap || models[b].grid.points != models[0].grid.points) {
        usage("--maps: '{}' is not a probability-map network on the first one's grid", model_files[b]);
      }
    }
  }
  model::locator_config lc;
  lc.method = fusion::method::averaging;  // the agent never fuses (estimate() only): no fusion precondition
  lc.precision = nn::weight_precision_from_string(c.precision);
  lc.threads = c.threads;
  model::locator locator(std::move(models), header, lc);
  const std::uint64_t model_id = models_id(model_files);
  capture::nexmon_grouper grouper(header.numerology, num_rx, num_tx, decode);
  frame_source source(c);

  if (mqtt.client_id.empty()) mqtt.client_id = fmt::format("csipos-agent-{}-{}", c.site, c.ap);
  live::mqtt_client client(mqtt, {}, [&](live::mqtt_client::event what, std::string_view reason) {
    if (what == live::mqtt_client::event::lost) fmt::print(stderr, "agent {}: broker: {}; reconnecting\n", c.ap, reason);
  });
  client.connect();
  install_stop_request_handlers();
  fmt::print(stderr, "agent {}: site '{}', AP {} of the models ({} network{}, {} x {} antennas, W = {}), {}, broker {}:{}\n", c.ap,
             c.site, ap + 1, tx.size(), tx.size() == 1 ? "" : "s", num_rx, num_tx, header.numerology.num_subcarriers,
             c.replay.empty() ? fmt::format("listening on UDP {} ({} KiB receive buffer)", c.listen, source.receive_buffer() / 1024)
                              : fmt::format("replaying '{}' at {}x", c.replay, c.rate),
             mqtt.host, mqtt.port);

  io::dataset_chunk chunk;
  model::locator::estimates est;
  const auto d = static_cast<std::size_t>(header.num_dims), b_count = tx.size();
  const std::size_t row_size = static_cast<std::size_t>(header.numerology.num_subcarriers * num_rx * num_tx);
  std::uint64_t published = 0, unusable = 0, other_devices = 0, batches = 0, queue_full = 0;
  std::map<std::string, std::uint64_t> failures;
  std::vector<double> latency_s;  // packet complete -> report queued, per packet
  std::vector<capture::nexmon_row> ready;
  std::vector<double> completed_at;
  // Reports for the packets in `ready`, as one batch through the networks: when packets come
  // faster than one at a time can be computed, the ones waiting share a pass (the weights are
  // read once per batch, the cost of a batch-1 pass), so the agent keeps up instead of falling
  // behind; at low rates every batch is one packet.
  const auto report_ready = [&] {
    const std::size_t n = ready.size();
    // Made once for a full batch; a smaller one only shrinks the vectors (no allocation).
    if (chunk.csi.empty()) chunk = io::make_chunk(header, static_cast<std::size_t>(c.max_batch));
    chunk.num_samples = n;
    chunk.positions.resize(n * d);
    chunk.csi[0].resize(n * row_size);
    for (std::size_t i = 0; i < n; ++i) std::copy(ready[i].csi.begin(), ready[i].csi.end(), chunk.csi[0].begin() + static_cast<std::ptrdiff_t>(i * row_size));
    try {
      locator.estimate(chunk, est, c.maps);
    } catch (const error& e) {  // e.g. maps asked of networks without one grid: every packet fails alike
      failures[e.what()] += n;
      ready.clear();
      completed_at.clear();
      return;
    }
    ++batches;
    const std::size_t k = c.maps ? est.maps.size() / (n * b_count) : 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!est.usable[i]) {
        ++unusable;
        continue;
      }
      if (client.in_flight() >= static_cast<std::size_t>(c.max_queued)) {  // the broker is away (or slow): bounded
        ++queue_full;
        continue;
      }
      live::device_report r{.site = c.site, .ap = c.ap, .device = device_name(ready[i].source_mac), .time_s = ready[i].time_s,
                            .sequence = ready[i].sequence, .model_id = model_id, .dims = static_cast<int>(d), .tx = {}};
      for (std::size_t b = 0; b < b_count; ++b) {
        const auto m = est.means.begin() + static_cast<std::ptrdiff_t>((i * b_count + b) * d);
        const auto v = est.covariances.begin() + static_cast<std::ptrdiff_t>((i * b_count + b) * d * d);
        live::tx_estimate t{.tx = tx[b], .mean = {m, m + static_cast<std::ptrdiff_t>(d)}, .covariance = {v, v + static_cast<std::ptrdiff_t>(d * d)}, .map = {}};
        if (k > 0) {
          const auto p = est.maps.begin() + static_cast<std::ptrdiff_t>((i * b_count + b) * k);
          t.map.assign(p, p + static_cast<std::ptrdiff_t>(k));
        }
        r.tx.push_back(std::move(t));
      }
      try {  // a report that cannot be sent (a non-finite moment) is counted, not fatal
        client.publish(live::report_topic(c.site, c.ap, r.device), live::encode_report(r), 1);
        ++published;
        if (latency_s.size() < (1u << 22)) latency_s.push_back(steady_s() - completed_at[i]);
      } catch (const error& e) {
        // By reason (the message names the device: without a cap, every failing device a key).
        ++failures[failures.size() < 16 || failures.contains(e.what()) ? std::string(e.what()) : std::string("other reasons")];
      }
    }
    ready.clear();
    completed_at.clear();
  };
  const auto take = [&](const frame_source::frame& f) {
    auto row = grouper.add(f.payload, f.time_s);
    if (!row) return;
    if (!devices.empty() && !devices.contains(row->source_mac)) {
      ++other_devices;
      return;
    }
    ready.push_back(std::move(*row));
    completed_at.push_back(steady_s());
  };
  double last_frame = steady_s(), last_expiry = steady_s(), frames_clock_s = 0.0;
  bool frames_seen = false;  // --idle-exit counts from the last frame, once there was one
  while (!stop_requested()) {
    auto frame = source.next(0.02);
    if (frame) {
      last_frame = steady_s();
      frames_seen = true;
      frames_clock_s = frame->time_s;
      take(*frame);
      // Whatever else has already arrived (never waiting), up to a batch of packets.
      for (int more = 0; more < 4096 && ready.size() < static_cast<std::size_t>(c.max_batch); ++more) {
        frame = source.next(0.0);
        if (!frame) break;
        frames_clock_s = frame->time_s;
        take(*frame);
      }
    }
    if (!ready.empty()) report_ready();
    if (!frame && source.ended()) break;
    // Live frames carry arrival times (epoch); replayed ones the capture's, so a replay expires
    // packets on its own clock.
    const double now = steady_s();
    if (now - last_expiry >= 0.01) {
      grouper.expire(c.replay.empty() ? epoch_s() : frames_clock_s, c.max_frame_age_s);
      last_expiry = now;
    }
    if (c.idle_exit_s > 0 && frames_seen && now - last_frame >= c.idle_exit_s) break;
  }
  const bool drained = client.drain(10.0);
  client.disconnect();
  const auto& g = grouper.report();
  std::string dropped, notes;
  for (const auto& [why, n] : g.dropped) dropped += fmt::format("{}{} {}", dropped.empty() ? " (dropped: " : ", ", n, why);
  if (!dropped.empty()) dropped += ")";
  for (const auto& [why, n] : failures) notes += fmt::format("; {} packets not reported: {}", n, why);
  if (client.refused_publishes() > 0) notes += fmt::format("; {} reports refused by the broker (its ACL?)", client.refused_publishes());
  if (queue_full > 0) notes += fmt::format("; {} reports dropped: {} awaited the broker (--max-queued)", queue_full, c.max_queued);
  if (!drained) notes += fmt::format("; {} not acknowledged by the broker", client.in_flight());
  fmt::print(stderr,
             "agent {}: {} frames, {} packets{}; {} reports published, {} packets unusable (zero CSI), {} of other devices; "
             "{} batches; packet to report p50 {:.0f} us, p99 {:.0f} us{}\n",
             c.ap, g.packets_read, g.rows_kept, dropped, published, unusable, other_devices, batches, 1e6 * percentile(latency_s, 0.5),
             1e6 * percentile(latency_s, 0.99), notes);
  if (!drained) raise("agent {}: {} reports were not acknowledged by the broker (lost)", c.ap, client.in_flight());
}

}  // namespace

void add_agent_command(CLI::App& app) {
  struct options {
    agent_config agent;
    live::mqtt_config mqtt;
    std::vector<std::string> models;
  };
  auto o = std::make_shared<options>();
  auto* cmd = add_sibling_subcommand(app, "agent");
  cmd->add_option("--site", o->agent.site, "the site (the topics' <site>)")->required();
  cmd->add_option("--ap", o->agent.ap, "this AP's name in the topics (the broker's ACL names it)")->required();
  cmd->add_option("--model", o->models, "a checkpoint of this AP's networks (repeat: one per TX antenna)")->required();
  cli_field_binder fields(*cmd);
  visit_fields(fields, o->agent);
  visit_fields(fields, o->mqtt);
  cmd->callback([o] { run(o->agent, o->mqtt, o->models); });
}

}  // namespace csipos::app
