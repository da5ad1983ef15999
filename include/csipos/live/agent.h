// SPDX-License-Identifier: MIT
// One AP of the live system: its Nexmon CSI frames grouped into packets
// (capture/nexmon_grouper.h), each packet through the AP's per-TX networks in their Torch-free
// form (model/locator.h), one report per packet and device (live/report_message.h) handed to a
// publisher. Where the frames come from (a UDP socket, a capture replayed) and where the
// reports go (MQTT) are the caller's: `csipos agent` gives it both, the unit tests fakes
// (tests/unit/live/agent_test.cpp).
#pragma once

#include "csipos/capture/nexmon.h"
#include "csipos/capture/nexmon_grouper.h"
#include "csipos/capture/record_stream.h"
#include "csipos/core/fields.h"
#include "csipos/io/dataset.h"
#include "csipos/live/report_message.h"
#include "csipos/model/inference_model.h"
#include "csipos/model/locator.h"

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

namespace csipos::live {

/// What the agent's input carries: Nexmon CSI frames (UDP payloads, several per packet), or
/// the AX200/AX210 tools' records, one per packet (capture/record_stream.h).
enum class frame_format { nexmon, feitcsi, picoscenes };
std::string to_string(frame_format format);
frame_format frame_format_from_string(const std::string& name);
inline void parse(const std::string& name, frame_format& out) { out = frame_format_from_string(name); }

/// What an agent does with its frames (the command adds where they come from and MQTT).
struct agent_config {
  /// The site and this AP's name in the topics (live::valid_name).
  std::string site, ap;
  /// What the frames are.
  frame_format format = frame_format::nexmon;
  /// The chip's number format (capture/nexmon.h).
  capture::nexmon_chip chip = capture::nexmon_chip::bcm4366c0;
  bool q_before_i = false;
  /// Transmitters to report (MAC addresses aa:bb:cc:dd:ee:ff); empty: every one heard.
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
  /// Inference weights (nn/dense_network.h).
  nn::weight_precision precision = nn::weight_precision::f32;
  /// Reports waiting for the broker's acknowledgement at most (an outage queues them); beyond
  /// it new reports are dropped and counted, so an outage cannot exhaust the memory.
  int max_queued = 100000;
};

template <typename Visitor, typename Config>
  requires std::is_same_v<std::remove_const_t<Config>, agent_config>
void visit_fields(Visitor& v, Config& c) {
  v.field("site", c.site, {.flag = "--site", .help = "the site (the topics' <site>)"});
  v.field("ap", c.ap, {.flag = "--ap", .help = "this AP's name in the topics (the broker's ACL names it)"});
  v.field("format", c.format, {.flag = "--format", .help = "the frames: nexmon (UDP frames), feitcsi or picoscenes (records)"});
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
}

/// Checks every field (names, MAC addresses, ranges); throws csipos::error naming it.
void validate(const agent_config& config);

/// Where the reports go: MQTT (QoS 1) in the agent, a list in the tests.
class report_publisher {
 public:
  virtual ~report_publisher() = default;
  /// Queues one report; throws csipos::error when it cannot.
  virtual void publish(const std::string& topic, std::span<const std::uint8_t> payload) = 0;
  /// Reports handed over but not yet acknowledged.
  virtual std::size_t in_flight() const = 0;
};

struct agent_counters {
  std::uint64_t published = 0, unusable = 0, other_devices = 0, batches = 0, queue_full = 0;
  /// Packets not reported, by reason (at most 16 reasons, then "other reasons").
  std::map<std::string, std::uint64_t> failures;
  /// Packet complete to report handed over [s], per packet (the first 4 M).
  std::vector<double> latency_s;
};

class agent {
 public:
  /// The AP's networks (one per TX antenna, all of one AP, on one OFDM grid and antenna count;
  /// throws csipos::error naming `files` otherwise) and the reports' model id.
  agent(agent_config config, std::vector<model::inference_model> models, const std::vector<std::string>& files,
        std::uint64_t model_id, report_publisher& out);

  /// One frame as it arrived (Nexmon: a UDP payload; FeitCSI, PicoScenes: one whole record):
  /// capture_time_s is its time (the kernel's receive time, or the capture's), now_s the caller's
  /// monotonic clock (for the latency). A frame that completes a packet of a reported device
  /// queues the packet.
  void take(std::span<const std::uint8_t> payload, double capture_time_s, double now_s);
  /// Packets queued, at most max_batch of them wait for report_ready.
  std::size_t num_ready() const { return ready_.size(); }
  bool batch_full() const { return ready_.size() >= static_cast<std::size_t>(config_.max_batch); }
  /// The queued packets through the networks as one batch, one report each handed over; `now_s`
  /// is the clock of take(), read as each report is handed over, so the latency holds the
  /// networks' time and the publishing, not only the wait for the batch.
  void report_ready(const std::function<double()>& now_s);
  /// Drops packets still missing frames after max_frame_age_s at capture time now_s.
  void expire(double capture_time_s);

  const agent_counters& counters() const { return counters_; }
  const capture::import_report& frames() const { return records_ ? records_->report() : grouper_->report(); }
  /// The header of the rows the networks read: one AP, named as in the networks' training data.
  const io::dataset_header& header() const { return header_; }
  /// The networks' AP as their training data names it (NN fusion's weights name it so too).
  const std::string& model_ap() const { return header_.aps[0].name; }
  /// Each network's TX antenna in the reports (nullopt: a network of every TX antenna).
  const std::vector<std::optional<int>>& tx() const { return tx_; }
  /// The reports' grid id: the networks' grid (grid/grid_fingerprint.h), or 0 when they were
  /// trained on different grids (then the service can fuse only their moments).
  std::uint64_t grid_id() const { return grid_id_; }
  /// Whether the reports state calibrated covariances (report flags bit 1): every network has
  /// a calibration (model/model.h), which the locator applies.
  bool calibrated() const { return calibrated_; }

 private:
  agent_config config_;
  io::dataset_header header_;
  bool carrier_recorded_;  // the networks' checkpoints name their carrier
  std::vector<std::optional<int>> tx_;
  std::set<std::array<std::uint8_t, 6>> devices_;
  std::uint64_t model_id_;
  std::uint64_t grid_id_;
  bool calibrated_;
  report_publisher& out_;
  model::locator locator_;
  std::optional<capture::nexmon_grouper> grouper_;  // Nexmon input
  std::optional<capture::record_decoder> records_;  // FeitCSI or PicoScenes input
  io::dataset_chunk chunk_;
  model::locator::estimates estimates_;
  std::vector<capture::nexmon_row> ready_;
  std::vector<double> completed_at_;
  agent_counters counters_;
};

/// FNV-1a over the networks' content checksums (their checkpoints' metadata and inference form),
/// in order: the reports' model id, so the service (and a log) can tell which models produced
/// them.
std::uint64_t models_id(const std::vector<model::inference_model>& models);

/// The agent's exit line: frames, packets, reports, drops by reason, latency quantiles.
std::string summary(const agent& a);

}  // namespace csipos::live
