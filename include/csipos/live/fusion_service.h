// SPDX-License-Identifier: MIT
// The paper's central processor, live: reports in, positions out. Each report is decoded and
// checked as it arrives (the network thread), queued, grouped per device and packet with the
// other APs' reports (live/report_aligner.h), fused (live/position_fix.h, through fusion::fuse),
// tracked (fusion/position_tracker.h) and handed to a publisher. The broker, the clock and the
// publisher are the caller's: `csipos fusion-service` gives it MQTT and the steady clock, the
// unit tests a fake publisher and times of their own (tests/unit/live/fusion_service_test.cpp).
#pragma once

#include "csipos/core/fields.h"
#include "csipos/fusion/fuse.h"
#include "csipos/fusion/position_tracker.h"
#include "csipos/fusion/rule_calibration.h"
#include "csipos/live/position_fix.h"
#include "csipos/live/report_aligner.h"

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace csipos::live {

/// Scale-out: instance `index` of `count` fuses the devices that hash to it (device_partition).
struct partition {
  std::uint32_t index = 0, count = 1;
  friend bool operator==(const partition&, const partition&) = default;
};
/// "K/N" with 0 <= K < N <= 1024; throws csipos::error naming the text otherwise.
partition partition_from_string(std::string_view text);
std::string to_string(const partition& p);

/// What the service does besides its broker connection, its fusion context and its outputs.
struct fusion_service_config {
  /// The site whose reports it fuses (the topics' <site>).
  std::string site;
  /// The fusion rule.
  fusion::method method = fusion::method::gaussian_conflation;
  aligner_config align;
  fusion::tracker_config track;
  /// Publish each packet's fused position without the tracker.
  bool no_track = false;
  /// Reports waiting to be fused at most; beyond it they are dropped (counted), >= 1.
  int queue = 10000;
  partition part;
  /// The site's area [m] (empty: unknown, nothing checked). A report whose mean lies outside it by
  /// more than area_margin_m, or whose variance is wider than the area (no map over it spreads
  /// wider), is rejected and counted: it cannot be a network's estimate of this site.
  std::vector<double> area_min_m, area_max_m;
  double area_margin_m = 2.0;
  /// The grid the rule fuses maps on (grid/grid_fingerprint.h; 0: none, nothing checked). Where
  /// the rule reads maps, a report whose grid id differs - or is 0, from an agent of report
  /// version 1 - is rejected and counted: its maps' cells are other points, even when their
  /// count matches.
  std::uint64_t maps_grid_id = 0;
};

template <typename Visitor, typename Config>
  requires std::is_same_v<std::remove_const_t<Config>, fusion_service_config>
void visit_fields(Visitor& v, Config& c) {
  v.field("site", c.site, {.flag = "--site", .help = "the site whose reports to fuse (the topics' <site>)"});
  v.field("method", c.method,
          {.flag = "--method", .help = "avg, gauss (Gaussian conflation), gauss-full (with each map's full covariance), prob "
                                       "(probability conflation of the maps: agents with --maps, and --grid-from) or nn (NN "
                                       "fusion of the maps: agents with --maps, and --nn-weights)"});
  visit_fields(v, c.align);
  visit_fields(v, c.track);
  v.field("no_track", c.no_track, {.flag = "--no-track", .help = "publish each packet's fused position without the tracker"});
  v.field("queue", c.queue, {.flag = "--queue", .help = "reports waiting to be fused at most (then dropped, counted)", .min = 1});
  v.field("area_margin_m", c.area_margin_m,
          {.flag = "--area-margin", .help = "reject report means this far outside the site's area [m] (the area: --floor or --grid-from)", .min = 0.0});
  // part is not a field: it is one value written K/N (partition_from_string), the command's --partition.
}

/// Checks every field; throws csipos::error naming it ("fusion_service_config::site = ...").
void validate(const fusion_service_config& config);

/// Where the positions go: MQTT and the map page in the service, a list in the tests.
class position_publisher {
 public:
  virtual ~position_publisher() = default;
  /// One position: the fix and its message (encode_position), for topic position_topic.
  virtual void publish(const position_fix& fix, const std::string& message) = 0;
};

/// Everything the service counted (its exit line and periodic stats print them).
struct fusion_service_counters {
  aligner_counters aligner;
  /// Decoded and queued, dropped because the queue was full, of other partitions' devices.
  std::uint64_t decoded = 0, queue_full = 0, other_partition = 0;
  /// Reports that arrived after finish() (while the last positions went out): not fused.
  std::uint64_t after_finish = 0;
  /// Refused before the queue, by reason.
  std::map<std::string, std::uint64_t> rejected;
  /// Packets that could not be fused, by reason.
  std::map<std::string, std::uint64_t> not_fused;
  std::uint64_t published = 0;
  /// NN fusion: packets averaged (one of its maps missing), maps it has no slot for.
  std::uint64_t averaged = 0, unused_maps = 0;
  /// Positions averaged from networks on different grids (position_fix::mixed_grids).
  std::uint64_t mixed_grids = 0;
  /// Fixes older than their track's last, passed through untracked.
  std::uint64_t out_of_order = 0;
  /// With a rule calibration: fixes whose covariance it calibrated, and those it could not, by
  /// reason (another set of receivers than it was fitted on, inputs calibrated otherwise).
  std::uint64_t calibrated = 0;
  std::map<std::string, std::uint64_t> uncalibrated;
};

/// The counters as the service's periodic and exit lines print them.
std::string summary(const fusion_service_counters& c);

class fusion_service {
 public:
  /// `context` is the rule's (fusion/fuse.h; its grid or layer outlive the service); `nn_slots`
  /// are NN fusion's slots in its layer's order (empty for the other rules).
  /// With `calibration` (fusion-service --calibration: the rule's, pipeline/fusion_calibration_file.h),
  /// each fix of the receivers it was fitted on has its covariance calibrated before the tracker,
  /// and states the calibrated ellipses (position_fix::ellipse_scales). Throws csipos::error when
  /// it is of another rule or temperature.
  fusion_service(fusion_service_config config, fusion::fuse_context context, std::vector<receiver_id> nn_slots,
                 position_publisher& out, std::optional<fusion::rule_calibration> calibration = std::nullopt);

  /// One message as it arrived at arrived_s [s, the caller's monotonic clock]: decoded, checked
  /// (site, partition) and queued, or counted as rejected. Never throws; any thread.
  void receive(std::string_view topic, std::span<const std::uint8_t> payload, double arrived_s);
  /// Whether the broker connection is up. While it is away the aligner's clock stands still:
  /// the reports queued at the agents arrive after it returns, and a packet must not give up on
  /// its APs meanwhile.
  void set_connected(bool connected);

  /// Waits until a report is queued, at most timeout_s [s of real time].
  void wait_for_reports(double timeout_s);
  /// One turn of the service at now_s: every queued report into the aligner, the sets that are
  /// complete or have waited long enough fused, tracked and published. Returns the number
  /// published.
  std::size_t step(double now_s);
  /// Shutdown: what is queued and every packet still waiting, published.
  std::size_t finish(double now_s);

  /// The APs a packet waits for now (the configured ones, or those heard recently).
  std::vector<std::string> expected_aps(double now_s) const;
  /// When the last report to fuse was queued, or the last step during an outage (an outage is
  /// not idleness) [s, the caller's clock]; nullopt before the first: for --idle-exit.
  std::optional<double> last_activity_s() const;
  fusion_service_counters counters() const;
  const fusion_service_config& config() const { return config_; }

 private:
  std::string implausible(const device_report& report) const;
  // Scales the fix's covariance by the rule's calibration when it is what that was fitted on.
  void calibrate(const aligned_set& set, position_fix& fix);
  struct queued {
    device_report report;
    double arrived_s;
  };
  struct track {
    fusion::position_tracker tracker;
    double last_update_s = 0.0;  // service clock (outages excluded)
  };
  void publish_sets(std::vector<aligned_set>& sets, double clock_s);
  // Everything queued into the aligner at now_s (sets it completes into `sets`); returns the
  // aligner's clock, outages left out.
  double align_queued(double now_s, std::vector<aligned_set>& sets);
  void advance_clock(double now_s);

  fusion_service_config config_;
  fusion::fuse_context context_;
  std::vector<receiver_id> nn_slots_;
  std::optional<fusion::rule_calibration> calibration_;
  position_publisher& out_;
  bool with_maps_ = false;

  // Shared with receive()'s thread.
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<queued> queue_;
  fusion_service_counters received_;  // decoded, queue_full, other_partition, rejected
  std::optional<double> last_activity_s_;
  bool connected_ = true;
  bool finished_ = false;  // finish() began: later reports are counted, not queued

  // The service loop's own.
  report_aligner aligner_;
  std::map<std::string, track> trackers_;
  fusion_service_counters fused_;  // not_fused, published, averaged, unused_maps, out_of_order
  double paused_s_ = 0.0;
  std::optional<double> last_step_s_;
  double last_prune_s_ = 0.0;
};

}  // namespace csipos::live
