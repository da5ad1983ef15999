// SPDX-License-Identifier: MIT
// Which reports belong together: the fusion service hears each AP's report of a
// device's packet separately, in any order, some late, some twice (QoS 1 redelivers), some never.
// The aligner groups them per device into one set per packet - by the packet's 802.11 sequence
// number, or by capture time within a window for devices whose APs' clocks agree - and hands a
// set on as soon as every expected AP has reported, or when it has waited long enough.
#pragma once

#include "csipos/core/fields.h"
#include "csipos/live/report_message.h"

#include <cstdint>
#include <deque>
#include <map>
#include <string>
#include <type_traits>
#include <vector>

namespace csipos::live {

enum class align_key {
  /// The packet's sequence number (the same frame heard by every AP carries one).
  sequence,
  /// Capture times within aligner_config::time_window_s (APs with synchronised clocks).
  time,
};
std::string to_string(align_key key);
align_key align_key_from_string(const std::string& name);
inline void parse(const std::string& name, align_key& out) { out = align_key_from_string(name); }

struct aligner_config {
  align_key key = align_key::sequence;
  /// The APs a set waits for; empty: every AP heard from within ap_timeout_s.
  std::vector<std::string> aps{};
  /// How long a set waits for its missing APs after its first report arrived [s], > 0.
  double wait_s = 0.05;
  /// key = time: reports of one packet have capture times at most this far apart [s], > 0;
  /// below half the device's packet interval, or two packets merge.
  double time_window_s = 0.002;
  /// aps empty: an AP not heard from for this long is no longer waited for [s], > 0.
  double ap_timeout_s = 2.0;
  /// Open sets per device; beyond it the oldest is handed on early (counted), >= 1.
  int max_open_sets = 64;
  /// Devices tracked at once; reports of further devices are dropped (counted), >= 1.
  int max_devices = 4096;
  /// A device not heard from for this long is forgotten (its late reports then start anew) [s], > 0.
  double device_timeout_s = 60.0;
};

template <typename Visitor, typename Config>
  requires std::is_same_v<std::remove_const_t<Config>, aligner_config>
void visit_fields(Visitor& v, Config& c) {
  v.field("key", c.key, {.flag = "--align", .help = "group reports by packet sequence number or capture time"});
  v.field("aps", c.aps, {.flag = "--aps", .help = "the APs each packet waits for (default: every AP heard recently)"});
  v.field("wait_s", c.wait_s, {.flag = "--wait", .help = "how long a packet waits for its missing APs [s]", .min = 0.0, .min_open = true});
  v.field("time_window_s", c.time_window_s,
          {.flag = "--time-window", .help = "--align time: capture times of one packet differ by at most [s]", .min = 0.0, .min_open = true});
  v.field("ap_timeout_s", c.ap_timeout_s,
          {.flag = "--ap-timeout", .help = "an AP silent this long is no longer waited for [s]", .min = 0.0, .min_open = true});
  v.field("max_open_sets", c.max_open_sets, {.flag = "--max-open", .help = "packets waiting per device", .min = 1});
  v.field("max_devices", c.max_devices, {.flag = "--max-devices", .help = "devices tracked at once", .min = 1});
  v.field("device_timeout_s", c.device_timeout_s,
          {.flag = "--device-timeout", .help = "a device silent this long is forgotten [s]", .min = 0.0, .min_open = true});
}

void validate(const aligner_config& config);

/// One packet of one device as the APs reported it.
struct aligned_set {
  std::string device;
  std::uint32_t sequence = 0;
  /// The earliest capture time among the reports [s] (the APs' clocks).
  double time_s = 0.0;
  /// When its first report arrived [s, the service's monotonic clock]: one clock for every
  /// packet of a device, whichever APs heard it (what the tracker runs on with key = sequence).
  double first_arrival_s = 0.0;
  std::vector<device_report> reports;
  /// Expected APs that did not report in time (empty for a complete set).
  std::vector<std::string> missing_aps;
};

struct aligner_counters {
  std::uint64_t reports = 0, complete_sets = 0, partial_sets = 0;
  /// A report for a packet already handed on (complete, or after wait_s) by an AP not in it / a
  /// second report of one AP (a QoS 1 redelivery, before or after its packet was handed on).
  std::uint64_t late = 0, duplicates = 0;
  /// Of the late: reports of an AP the packet did not wait for, not yet heard when it was handed
  /// on (without `aps`, a newly started AP's first packets are fused without it).
  std::uint64_t late_unexpected = 0;
  /// Sets handed on early because a device had max_open_sets waiting / reports of devices beyond max_devices.
  std::uint64_t evicted_sets = 0, dropped_devices = 0;
  /// Reports of APs outside a given `aps` list: dropped (fused into some packets and late for
  /// others, by arrival order, they would make packets of one device unlike each other).
  std::uint64_t other_aps = 0;
};

class report_aligner {
 public:
  explicit report_aligner(const aligner_config& config);

  /// A report that arrived at now_s (the service's monotonic clock [s]); a set it completes is
  /// appended to `out`.
  void add(device_report report, double now_s, std::vector<aligned_set>& out);
  /// Hands on every set that has waited wait_s by now_s and forgets silent devices (call it
  /// regularly, e.g. every wait_s / 4).
  void expire(double now_s, std::vector<aligned_set>& out);
  /// Hands on every open set (shutdown).
  void flush(double now_s, std::vector<aligned_set>& out);
  std::size_t num_devices() const { return devices_.size(); }

  const aligner_counters& counters() const { return counters_; }
  /// The APs a set currently waits for (aps, or those heard within ap_timeout_s).
  std::vector<std::string> expected_aps(double now_s) const;

 private:
  struct device_state {
    std::vector<aligned_set> open;  // packets waiting, oldest first
    // Packets handed on within late_horizon_s: key (sequence or capture time), when, and the
    // APs it expected - aps[0, reported) were in it (a report of one of them again is a
    // redelivery, not a late report), the rest were missing.
    struct handed_on {
      double key = 0.0, when_s = 0.0;
      std::vector<std::string> aps;
      std::size_t reported = 0;
    };
    std::deque<handed_on> recent;
    double last_heard_s = 0.0;
  };
  void hand_on(device_state& d, std::size_t index, double now_s, std::vector<aligned_set>& out);
  // f(ap) for every expected AP until one returns false; whether all returned true.
  template <typename F>
  bool all_expected_aps(double now_s, F&& f) const;
  // The handed-on packet `r` belongs to, or nullptr.
  const device_state::handed_on* already_handed_on(device_state& d, const device_report& r, double now_s) const;
  // How long a handed-on packet's key marks its stragglers as late: 10 wait_s (a report later
  // than that is indistinguishable from a new packet with a recycled sequence number).
  double late_horizon_s() const { return 10.0 * config_.wait_s; }

  aligner_config config_;
  std::map<std::string, device_state> devices_;
  std::map<std::string, double> last_heard_s_;  // per AP
  aligner_counters counters_;
};

}  // namespace csipos::live
