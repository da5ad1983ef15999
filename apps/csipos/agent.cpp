// SPDX-License-Identifier: MIT
// csipos agent --site S --ap NAME --model tx0.ckpt [--model tx1.ckpt ...] [--format nexmon|feitcsi|picoscenes]
//              [--listen 0.0.0.0:5500 | --replay FILE [--rate 1.0] | --follow FILE | --feitcsi-server HOST:8008]
//              [--maps] [MQTT options]
// One AP of the live system (live/agent.h): its CSI frames - Nexmon's from UDP (nexmon_csi) or a
// pcap; FeitCSI's or PicoScenes' records from UDP, a file being written (--follow), FeitCSI's own
// UDP server, or a file replayed on its recorded clock - into one report per packet and device on
// csipos/v1/<site>/reports/<ap>/<device> (QoS 1). This file is the frame sources, the MQTT
// connection and the loop. SIGTERM or SIGINT (and the end of a replay) waits for the broker's
// acknowledgements and exits 0. Runs in csipos-live, without LibTorch: it reads its networks'
// inference form from the checkpoints (model/inference_model.h).
#include "commands.h"
#include "field_options.h"
#include "repeat_limiter.h"
#include "csipos/capture/format_guess.h"
#include "csipos/capture/nexmon_import.h"
#include "csipos/capture/pcap_reader.h"
#include "csipos/capture/record_stream.h"
#include "csipos/core/best_effort_output.h"
#include "csipos/core/error.h"
#include "csipos/core/heap_policy.h"
#include "csipos/core/host_port.h"
#include "csipos/core/stop_request.h"
#include "csipos/live/agent.h"
#include "csipos/live/mqtt_client.h"

#include <arpa/inet.h>
#include <fmt/format.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <thread>

namespace csipos::app {
namespace {

/// Where an agent's frames come from (the rest of its configuration is live::agent_config).
struct agent_input {
  /// Live input: the UDP address nexmon_csi sends to, "HOST:PORT".
  std::string listen = "0.0.0.0:5500";
  /// Replay input instead: a pcap of the frames, at `rate` times its recorded speed (0: as fast
  /// as the agent can).
  std::string replay;
  double rate = 1.0;
  /// UDP destination port of the frames in a replayed capture.
  int udp_port = 5500;
  /// FeitCSI or PicoScenes: a record file being written, read as it grows (live).
  std::string follow;
  /// FeitCSI's UDP server (FeitCSI --udp-socket; port 8008): the agent sends it `feitcsi_args`
  /// (FeitCSI's own options), receives its records and sends "stop" on exit.
  std::string feitcsi_server;
  std::string feitcsi_args;
  /// Exit after this long without a frame (counted from the start until the first) [s] (0: run
  /// until SIGTERM).
  double idle_exit_s = 0.0;
  /// Run networks trained on another AP than --ap names (a stand-in AP): refused otherwise.
  bool allow_other_ap = false;
};

template <typename Visitor, typename Config>
  requires std::is_same_v<std::remove_const_t<Config>, agent_input>
void visit_fields(Visitor& v, Config& c) {
  v.field("listen", c.listen, {.flag = "--listen", .help = "UDP address of the CSI frames (HOST:PORT)"});
  v.field("replay", c.replay, {.flag = "--replay", .help = "read the frames from this capture instead (pcap; feitcsi/picoscenes: their file)"});
  v.field("rate", c.rate, {.flag = "--rate", .help = "--replay: times the recorded speed (0: as fast as possible)", .min = 0.0});
  v.field("udp_port", c.udp_port, {.flag = "--udp-port", .help = "--replay: UDP port of the CSI frames", .min = 1, .max = 65535});
  v.field("follow", c.follow, {.flag = "--follow", .help = "feitcsi/picoscenes: read records from this file as it grows (live)"});
  v.field("feitcsi_server", c.feitcsi_server, {.flag = "--feitcsi-server", .help = "feitcsi: FeitCSI's UDP server HOST:PORT (it listens on 8008)"});
  v.field("feitcsi_args", c.feitcsi_args, {.flag = "--feitcsi-args", .help = "--feitcsi-server: FeitCSI's options, e.g. '--frequency 5500 --channel-width 80 --format HESU'"});
  v.field("allow_other_ap", c.allow_other_ap,
          {.flag = "--allow-other-ap", .help = "run networks trained on another AP than --ap (a stand-in); refused otherwise"});
  v.field("idle_exit_s", c.idle_exit_s,
          {.flag = "--idle-exit", .help = "exit after this long without a frame, from the start until the first [s] (0: never)", .min = 0.0});
}

double steady_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
double epoch_s() { return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count(); }

// For a capture the agent cannot read as --format: "; it reads as a FeitCSI capture: give
// --format feitcsi", or which importer reads it; "" when its first bytes are no known format's.
std::string format_hint(const std::string& path, live::frame_format asked) {
  const auto guess = capture::guess_capture_format(path);
  const auto as_capture = asked == live::frame_format::feitcsi      ? capture::capture_format::feitcsi
                          : asked == live::frame_format::picoscenes ? capture::capture_format::picoscenes
                                                                    : capture::capture_format::nexmon;
  if (!guess || *guess == as_capture) return {};
  const auto name = capture::display_name(*guess);
  switch (*guess) {
    case capture::capture_format::nexmon: return fmt::format("; it reads as {} capture: give --format nexmon", name);
    case capture::capture_format::feitcsi: return fmt::format("; it reads as {} capture: give --format feitcsi", name);
    case capture::capture_format::picoscenes: return fmt::format("; it reads as {} capture: give --format picoscenes", name);
    default: return fmt::format("; it reads as {} capture, which the agent does not read (csipos import {} does)", name, capture::to_string(*guess));
  }
}

// Where the frames come from: a UDP socket, or a capture replayed on the recorded clock.
class frame_source {
 public:
  struct frame {
    std::span<const std::uint8_t> payload;
    double time_s = 0.0;  // capture time: the pcap's, or arrival (seconds since the epoch)
  };
  frame_source(const agent_input& c, live::frame_format format, std::string ap) : config_(c), ap_(std::move(ap)), format_(format) {
    const bool records = format != live::frame_format::nexmon;
    const int modes = !c.replay.empty() + !c.follow.empty() + !c.feitcsi_server.empty();
    if (modes > 1) usage("give one of --replay, --follow and --feitcsi-server");
    if (!c.follow.empty() && !records) usage("--follow reads FeitCSI or PicoScenes records; give --format feitcsi or picoscenes");
    if (!c.feitcsi_server.empty() && format != live::frame_format::feitcsi) usage("--feitcsi-server needs --format feitcsi");
    if (!c.feitcsi_server.empty() && c.feitcsi_args.empty()) usage("--feitcsi-server needs --feitcsi-args (FeitCSI's options)");
    if (records) record_format_ = format == live::frame_format::feitcsi ? capture::record_format::feitcsi : capture::record_format::picoscenes;
    if (!c.replay.empty() && !records) {
      try {
        pcap_.emplace(c.replay);
      } catch (const error& e) {
        raise("{}{}", e.what(), format_hint(c.replay, format));
      }
      return;
    }
    if (!c.replay.empty() || !c.follow.empty()) {
      const auto& path = c.replay.empty() ? c.follow : c.replay;
      std::error_code ec;
      if (std::filesystem::is_directory(path, ec)) raise("cannot read '{}': it is a directory; give the record file", path);
      file_.open(path, std::ios::binary);
      if (!file_) raise("cannot read '{}': {}", path, std::strerror(errno));
      file_path_ = path;
      follow_ = !c.follow.empty();
      file_id_ = identity_of(path);
      clock_.emplace(*record_format_);
      return;
    }
    open_socket(c.feitcsi_server.empty() ? c.listen : "0.0.0.0:0");
    if (!c.feitcsi_server.empty()) {
      const auto server = parse_host_port(c.feitcsi_server);
      server_.sin_family = AF_INET;
      if (!server || server->port < 1 || inet_pton(AF_INET, server->host.c_str(), &server_.sin_addr) != 1) {
        usage("--feitcsi-server '{}': must be IPV4-ADDRESS:PORT, e.g. 127.0.0.1:8008", c.feitcsi_server);
      }
      server_.sin_port = htons(static_cast<std::uint16_t>(server->port));
      send_to_server(c.feitcsi_args);
    }
  }
  ~frame_source() {
    if (!config_.feitcsi_server.empty() && fd_ >= 0) send_to_server("stop");  // FeitCSI restores the card's state
    if (fd_ >= 0) ::close(fd_);
  }

  void open_socket(const std::string& listen) {
    const auto& c = config_;
    const auto address = parse_host_port(listen);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    if (!address || (address->port < 1 && c.feitcsi_server.empty()) || inet_pton(AF_INET, address->host.c_str(), &addr.sin_addr) != 1) {
      usage("--listen '{}': must be IPV4-ADDRESS:PORT, e.g. 0.0.0.0:5500", c.listen);
    }
    addr.sin_port = htons(static_cast<std::uint16_t>(address->port));
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) raise("cannot open a UDP socket: {}", std::strerror(errno));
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
      fd_ = -1;
      raise("cannot listen on UDP {}: {}", listen, std::strerror(e));
    }
    buffer_.resize(65536);
  }
  void send_to_server(const std::string& text) {
    if (::sendto(fd_, text.data(), text.size(), 0, reinterpret_cast<const sockaddr*>(&server_), sizeof server_) < 0) {
      raise("cannot send to FeitCSI's server {}: {}", config_.feitcsi_server, std::strerror(errno));
    }
  }
  frame_source(const frame_source&) = delete;
  frame_source& operator=(const frame_source&) = delete;

  /// The next frame; nullopt when none came (live) or none is due (replay) within timeout_s,
  /// or the capture ended (then ended() is true). The payload is valid until the next call.
  std::optional<frame> next(double timeout_s) {
    if (pcap_) return next_replayed(timeout_s);
    if (file_.is_open()) return next_record(timeout_s);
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
  /// A replayed frame read and waiting for its time: the input is not idle.
  bool holding() const { return pending_.has_value(); }
  /// What a replayed capture held besides the frames it gave: "; ..." clauses for the exit line.
  std::string notes() const {
    std::string n;
    if (other_port_ > 0) n += fmt::format("; {} packets of the capture not to UDP port {} (--udp-port)", other_port_, config_.udp_port);
    if (pcap_ && pcap_->truncated()) n += "; the capture ends in a truncated record (ignored)";
    if (follow_ && end_ > start_) n += fmt::format("; '{}' ends in an incomplete record ({} bytes; not reported)", file_path_, end_ - start_);
    if (reopened_ > 0) {
      n += fmt::format("; '{}' reopened {} times (truncated or replaced; {} bytes of a record cut short)", file_path_, reopened_,
                       dropped_bytes_);
    }
    return n;
  }
  /// The UDP receive buffer the kernel granted [bytes] (0 for a replay).
  int receive_buffer() const { return receive_buffer_; }
  /// Live input (frames timed on arrival) or a replay (on the capture's clock).
  bool replaying() const { return pcap_.has_value() || (file_.is_open() && !follow_); }

 private:
  // The next whole record of a file: replayed on its recorded clock, or followed as it grows
  // (timed when read: the tool appends each frame as it arrives).
  std::optional<frame> next_record(double timeout_s) {
    if (!pending_) {
      const double give_up = steady_s() + timeout_s;
      for (;;) {
        std::size_t take = 0;
        try {
          take = capture::record_length(*record_format_, std::span(buffer_).subspan(start_, end_ - start_));
        } catch (const error& e) {
          const auto hint = format_hint(file_path_, format_);
          raise("'{}': {}{}", file_path_, e.what(),
                hint.empty() ? fmt::format(" (is it a {} record file?)", capture::to_string(*record_format_)) : hint);
        }
        if (take > 0) {
          const auto record = std::span<const std::uint8_t>(buffer_).subspan(start_, take);
          start_ += take;
          double t = epoch_s();
          if (!follow_) {
            const auto clock = clock_->next(record);
            if (!clock) continue;  // unreadable: the decoder would only count it
            t = *clock;
          }
          pending_ = frame{record, t};
          break;
        }
        // More bytes: compact what is left, then read what the file has.
        if (start_ > 0) {
          std::copy(buffer_.begin() + static_cast<std::ptrdiff_t>(start_), buffer_.begin() + static_cast<std::ptrdiff_t>(end_), buffer_.begin());
          end_ -= start_;
          start_ = 0;
        }
        if (buffer_.size() - end_ < 65536) buffer_.resize(end_ + (1 << 20));
        file_.clear();
        file_.read(reinterpret_cast<char*>(buffer_.data() + end_), static_cast<std::streamsize>(buffer_.size() - end_));
        const auto got = static_cast<std::size_t>(file_.gcount());
        end_ += got;
        if (got > 0) continue;
        if (!follow_) {
          if (end_ > 0) print_best_effort(stderr, "agent {}: '{}' ends in an incomplete record ({} bytes); ignored\n", ap_, file_path_, end_);
          ended_ = true;
          return std::nullopt;
        }
        if (reopen_if_rotated()) continue;
        if (steady_s() >= give_up) return std::nullopt;
        std::this_thread::sleep_for(std::chrono::duration<double>(std::min(0.01, timeout_s)));
      }
    }
    if (follow_) return std::exchange(pending_, std::nullopt);  // live: no clock to keep
    return due(timeout_s);
  }

  // The followed file, once read to its end, truncated (the tool restarted with the same
  // --output-file) or replaced (a log rotated): reopened from its start, said and counted, or the
  // records written since would be lost - read at the old offset, or from the old file.
  bool reopen_if_rotated() {
    const auto now = identity_of(file_path_);
    if (!now) return false;  // gone for the moment (renamed, not yet made again): wait
    file_.clear();  // the read that found nothing set eof and fail: tellg() would say -1
    const auto offset = static_cast<std::uintmax_t>(std::max<std::streamoff>(file_.tellg(), 0));
    const bool replaced = !file_id_ || now->first != file_id_->first;
    if (!replaced && now->second >= offset) return false;
    std::ifstream again(file_path_, std::ios::binary);
    if (!again) return false;
    file_ = std::move(again);
    file_id_ = now;
    if (end_ > start_) dropped_bytes_ += end_ - start_;  // a record cut short by the change
    start_ = end_ = 0;
    ++reopened_;
    print_best_effort(stderr, "agent {}: '{}' was {}; reading it again from its start\n", ap_, file_path_,
                      replaced ? "replaced by another file" : "truncated");
    return true;
  }
  // A file's identity (device and inode) and size, or nothing when it cannot be read.
  static std::optional<std::pair<std::pair<dev_t, ino_t>, std::uintmax_t>> identity_of(const std::string& path) {
    struct stat st{};
    if (::stat(path.c_str(), &st) != 0) return std::nullopt;
    return std::pair{std::pair{st.st_dev, st.st_ino}, static_cast<std::uintmax_t>(st.st_size)};
  }

  // The pending frame once it is due on the recorded clock, `rate` times as fast (0: now),
  // waiting at most timeout_s.
  std::optional<frame> due(double timeout_s) {
    if (config_.rate > 0) {
      if (!first_) {
        // Start on the next whole 2 s of the wall clock (at least 0.5 s away): agents started
        // by hand a moment apart (the docs' two replays) then replay in step, and their reports
        // of one packet reach the service together, as live APs' do.
        const double epoch = epoch_s(), start = std::floor((epoch + 0.5) / 2.0) * 2.0 + 2.0;
        first_ = std::pair{pending_->time_s, steady_s() + (start - epoch)};
      }
      const double wait = first_->second + (pending_->time_s - first_->first) / config_.rate - steady_s();
      if (wait > timeout_s) {
        std::this_thread::sleep_for(std::chrono::duration<double>(timeout_s));
        return std::nullopt;
      }
      if (wait > 0) std::this_thread::sleep_for(std::chrono::duration<double>(wait));
    }
    return std::exchange(pending_, std::nullopt);
  }

  // The next frame once it is due on the recorded clock (scaled), waiting at most timeout_s.
  std::optional<frame> next_replayed(double timeout_s) {
    while (!pending_) {
      const auto packet = pcap_->next();
      if (!packet) {
        ended_ = true;
        return std::nullopt;
      }
      const auto udp = capture::udp_in_packet(pcap_->link_type(), packet->bytes);
      if (!udp || udp->destination_port != config_.udp_port) {
        ++other_port_;
        continue;
      }
      pending_ = frame{udp->payload, packet->time_s};
    }
    return due(timeout_s);
  }

  const agent_input& config_;
  std::string ap_;  // for its lines: "agent AP1: ..."
  std::optional<capture::pcap_reader> pcap_;
  std::optional<capture::record_format> record_format_;
  live::frame_format format_ = live::frame_format::nexmon;
  std::ifstream file_;  // --replay / --follow of FeitCSI or PicoScenes records
  std::string file_path_;
  bool follow_ = false;
  std::optional<std::pair<std::pair<dev_t, ino_t>, std::uintmax_t>> file_id_;  // --follow: the file being read
  std::size_t reopened_ = 0, dropped_bytes_ = 0;
  std::optional<capture::record_clock> clock_;
  std::size_t start_ = 0, end_ = 0;  // buffer_[start_, end_): bytes read, not yet cut into records
  sockaddr_in server_{};             // --feitcsi-server
  std::optional<std::pair<double, double>> first_;  // (capture time, steady time) of the first frame
  std::optional<frame> pending_;                     // read from the capture, not yet due
  int fd_ = -1, receive_buffer_ = 0;
  std::uint64_t other_port_ = 0;  // replayed packets that are no UDP frame to --udp-port
  std::vector<std::uint8_t> buffer_;
  bool ended_ = false;
};

// The reports over MQTT, QoS 1.
class mqtt_reports : public live::report_publisher {
 public:
  explicit mqtt_reports(live::mqtt_client& client) : client_(client) {}
  void publish(const std::string& topic, std::span<const std::uint8_t> payload) override { client_.publish(topic, payload, 1); }
  std::size_t in_flight() const override { return client_.in_flight(); }

 private:
  live::mqtt_client& client_;
};

void run(const live::agent_config& c, const agent_input& in, live::mqtt_config mqtt, const std::vector<std::string>& model_files) {
  use_reusable_heap();  // the allocator settings measured for batch-1 inference (core/heap_policy.h)
  ignore_sigpipe();     // a closed stderr loses log lines, not the agent
  validate_as_options(c, "agent_config");
  for (std::size_t i = 0; i < model_files.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (model_files[i] == model_files[j]) usage("--model '{}' is given twice (one network per TX antenna)", model_files[i]);
    }
  }
  validate_as_options(mqtt, "mqtt_config");
  std::vector<model::inference_model> models;  // their inference form: no LibTorch
  for (const auto& f : model_files) models.push_back(model::load_inference_model(f));
  if (mqtt.client_id.empty()) mqtt.client_id = fmt::format("csipos-agent-{}-{}", c.site, c.ap);
  repeat_limiter repeats;  // a connection lost every second is said every 30 s
  live::mqtt_client client(mqtt, {}, [&](live::mqtt_client::event what, std::string_view reason) {
    if (what != live::mqtt_client::event::lost) return;
    if (auto line = fmt::format("agent {}: broker: {}; reconnecting", c.ap, reason); repeats.admit(line)) print_best_effort(stderr, "{}\n", line);
  });
  for (const auto& w : client.warnings()) print_best_effort(stderr, "agent {}: {}\n", c.ap, w);
  mqtt_reports reports(client);
  const auto model_id = live::models_id(models);
  live::agent agent(c, std::move(models), model_files, model_id, reports);
  // Another AP's networks would publish that AP's positions as this one's: only when asked.
  if (c.ap != agent.model_ap() && !in.allow_other_ap) {
    usage("--ap {}, but the networks were trained on AP '{}' ('{}'): give --ap {}, or --allow-other-ap for a stand-in", c.ap,
          agent.model_ap(), model_files.front(), agent.model_ap());
  }
  frame_source source(in, c.format, c.ap);
  client.connect();
  install_stop_request_handlers();
  const auto& h = agent.header();
  print_best_effort(stderr, "agent {}: site '{}', AP '{}' of the models ({} network{}, {} x {} antennas, W = {}, {}), {}, broker {}:{}\n", c.ap,
             c.site, agent.model_ap(), agent.tx().size(), agent.tx().size() == 1 ? "" : "s", h.aps[0].num_rx, h.aps[0].num_tx,
             h.numerology.num_subcarriers,
             fmt::format("grid id {:016x}", agent.grid_id()),
             !in.replay.empty()           ? fmt::format("replaying '{}' {}", in.replay, in.rate > 0 ? fmt::format("at {}x", in.rate) : std::string("as fast as possible"))
             : !in.follow.empty()         ? fmt::format("following '{}'", in.follow)
             : !in.feitcsi_server.empty() ? fmt::format("receiving from FeitCSI's server {}", in.feitcsi_server)
                                          : fmt::format("listening on UDP {} ({} KiB receive buffer)", in.listen, source.receive_buffer() / 1024),
             mqtt.host, mqtt.port);
  if (c.ap != agent.model_ap()) {
    print_best_effort(stderr, "agent {}: note: the models call this AP '{}'; an NN fusion layer names its maps so, and must be fitted on "
               "data naming it '{}'\n", c.ap, agent.model_ap(), c.ap);
  }

  double last_frame = steady_s(), last_expiry = steady_s(), frames_clock_s = 0.0;
  double next_silence_note = steady_s() + 5.0;
  while (!stop_requested()) {
    auto frame = source.next(0.02);
    if (frame) {
      last_frame = steady_s();
      frames_clock_s = frame->time_s;
      agent.take(frame->payload, frame->time_s, steady_s());
      // Whatever else has already arrived (never waiting), up to a batch of packets.
      for (int more = 0; more < 4096 && !agent.batch_full(); ++more) {
        frame = source.next(0.0);
        if (!frame) break;
        frames_clock_s = frame->time_s;
        agent.take(frame->payload, frame->time_s, steady_s());
      }
    }
    if (agent.num_ready() > 0) agent.report_ready(steady_s);
    if (!frame && source.ended()) break;
    // Live frames carry arrival times (epoch); replayed ones the capture's, so a replay expires
    // packets on its own clock.
    const double now = steady_s();
    if (now - last_expiry >= 0.01) {
      agent.expire(source.replaying() ? frames_clock_s : epoch_s());
      last_expiry = now;
    }
    // Frames that make no packet (all of another bandwidth, shape or chip) would otherwise say so
    // only at exit: say it while it happens, every 30 s.
    if (now >= next_silence_note && agent.frames().packets_read > 0 && agent.frames().rows_kept == 0) {
      print_best_effort(stderr, "agent {}: {} frames and no packet so far: {}\n", c.ap, agent.frames().packets_read,
                        agent.frames().summary());
      next_silence_note = now + 30.0;
    }
    // From the start, until a first frame; a replay's frame waiting for its time (the start on
    // the next whole 2 s, a gap in the capture) is input to come, not idleness.
    if (source.holding()) last_frame = now;
    if (in.idle_exit_s > 0 && now - last_frame >= in.idle_exit_s) break;
  }
  // At the end of a capture the packets still missing frames are incomplete: counted, not kept open.
  if (source.ended()) agent.expire(std::numeric_limits<double>::infinity());
  const bool drained = client.drain(10.0);
  client.disconnect();
  const auto& counters = agent.counters();
  std::string notes = source.notes();
  if (client.refused_publishes() > 0) notes += fmt::format("; {} reports refused by the broker (its ACL?)", client.refused_publishes());
  if (counters.queue_full > 0) notes += fmt::format("; {} reports dropped: {} awaited the broker (--max-queued)", counters.queue_full, c.max_queued);
  if (!drained) notes += fmt::format("; {} not acknowledged by the broker", client.in_flight());
  print_best_effort(stderr, "agent {}: {}{}\n", c.ap, live::summary(agent), notes);
  if (!drained) raise("agent {}: {} reports were not acknowledged by the broker (lost)", c.ap, client.in_flight());
  // A refused report is lost as surely as an unacknowledged one (the broker's ACL for this user?).
  if (client.refused_publishes() > 0) {
    raise("agent {}: the broker refused {} of {} reports (lost; does its ACL let this user write csipos/v1/{}/reports/{}/#?)", c.ap,
          client.refused_publishes(), counters.published, c.site, c.ap);
  }
  // A whole capture read and not one packet made of it (no frame to --udp-port; frames of
  // another chip, bandwidth or shape than the networks'): the replay did nothing, which is an
  // error, not a success.
  if (source.ended() && agent.frames().rows_kept == 0) {
    const auto& file = !in.replay.empty() ? in.replay : in.follow;
    if (agent.frames().packets_read == 0) raise("agent {}: '{}' holds no CSI frame{}", c.ap, file, source.notes());
    raise("agent {}: {} frames of '{}' and not one packet for the networks: {}", c.ap, agent.frames().packets_read, file,
          agent.frames().summary());
  }
}

}  // namespace

void add_agent_command(CLI::App& app) {
  struct options {
    live::agent_config agent;
    agent_input input;
    live::mqtt_config mqtt;
    std::vector<std::string> models;
  };
  auto o = std::make_shared<options>();
  auto* cmd = add_sibling_subcommand(app, "agent");
  cli_field_binder fields(*cmd);
  visit_fields(fields, o->agent);
  cmd->get_option("--site")->required();
  cmd->get_option("--ap")->required();
  cmd->add_option("--model", o->models, "a checkpoint of this AP's networks (repeat: one per TX antenna)")->required();
  visit_fields(fields, o->input);
  visit_fields(fields, o->mqtt);
  cmd->callback([o, cmd] {
    // Flags of one input that another would ignore.
    const auto& in = o->input;
    if (cmd->count("--listen") > 0 && (!in.replay.empty() || !in.follow.empty() || !in.feitcsi_server.empty())) {
      usage("--listen is the live UDP input: give it, or one of --replay, --follow and --feitcsi-server");
    }
    if (cmd->count("--rate") > 0 && in.replay.empty()) usage("--rate is the speed of --replay");
    // FeitCSI and PicoScenes records carry whole packets: the options of Nexmon's UDP frames do nothing there.
    if (o->agent.format != live::frame_format::nexmon) {
      for (const char* flag : {"--chip", "--q-before-i", "--max-frame-age", "--udp-port"}) {
        if (cmd->count(flag) > 0) usage("{} is for Nexmon frames (--format nexmon); --format {} records carry whole packets", flag, to_string(o->agent.format));
      }
    }
    if (cmd->count("--udp-port") > 0 && in.replay.empty()) usage("--udp-port picks a replayed pcap's frames (live: --listen HOST:PORT)");
    if (!in.feitcsi_args.empty() && in.feitcsi_server.empty()) usage("--feitcsi-args are sent to --feitcsi-server: give it too");
    run(o->agent, o->input, o->mqtt, o->models);
  });
}

}  // namespace csipos::app
