// SPDX-License-Identifier: MIT
#include "csipos/live/report_aligner.h"

#include "csipos/core/error.h"

#include <algorithm>
#include <cmath>

namespace csipos::live {

std::string to_string(align_key key) { return key == align_key::sequence ? "sequence" : "time"; }

align_key align_key_from_string(const std::string& name) {
  if (name == "sequence") return align_key::sequence;
  if (name == "time") return align_key::time;
  raise("unknown alignment '{}'; must be sequence or time", name);
}

void validate(const aligner_config& config) {
  field_validator v("aligner_config");
  visit_fields(v, config);
  // A device's open packets are keyed by their 12-bit sequence number: more cannot be open.
  if (config.key == align_key::sequence && config.max_open_sets > 4096) {
    raise("aligner_config::max_open_sets = {}; grouped by sequence number at most 4096 packets of a device can be open (the number "
          "has 12 bits); for a replay of more packets at --rate 0, group by capture time (--align time)",
          config.max_open_sets);
  }
  for (std::size_t i = 0; i < config.aps.size(); ++i) {
    const auto& ap = config.aps[i];
    if (!valid_name(ap)) raise("aligner_config::aps: '{}' is not a valid AP name", ap);
    if (std::find(config.aps.begin(), config.aps.begin() + static_cast<std::ptrdiff_t>(i), ap) != config.aps.begin() + static_cast<std::ptrdiff_t>(i)) {
      raise("aligner_config::aps: '{}' is listed twice (a packet waits for each AP once)", ap);
    }
  }
}

report_aligner::report_aligner(const aligner_config& config) : config_(config) { validate(config); }

namespace {
bool reported(const aligned_set& set, const std::string& ap) {
  return std::any_of(set.reports.begin(), set.reports.end(), [&](const device_report& r) { return r.ap == ap; });
}
}  // namespace

template <typename F>
bool report_aligner::all_expected_aps(double now_s, F&& f) const {
  if (!config_.aps.empty()) return std::all_of(config_.aps.begin(), config_.aps.end(), f);
  return std::all_of(last_heard_s_.begin(), last_heard_s_.end(),
                     [&](const auto& heard) { return now_s - heard.second > config_.ap_timeout_s || f(heard.first); });
}

std::vector<std::string> report_aligner::expected_aps(double now_s) const {
  std::vector<std::string> out;
  all_expected_aps(now_s, [&](const std::string& ap) {
    out.push_back(ap);
    return true;
  });
  return out;
}

const report_aligner::device_state::handed_on* report_aligner::already_handed_on(device_state& d, const device_report& r,
                                                                                  double now_s) const {
  while (!d.recent.empty() && now_s - d.recent.front().when_s > late_horizon_s()) d.recent.pop_front();
  const auto it = std::find_if(d.recent.begin(), d.recent.end(), [&](const auto& k) {
    return config_.key == align_key::sequence ? k.key == r.sequence : std::abs(k.key - r.time_s) <= config_.time_window_s;
  });
  return it == d.recent.end() ? nullptr : &*it;
}

void report_aligner::hand_on(device_state& d, std::size_t index, double now_s, std::vector<aligned_set>& out) {
  auto set = std::move(d.open[index]);
  d.open.erase(d.open.begin() + static_cast<std::ptrdiff_t>(index));
  all_expected_aps(now_s, [&](const std::string& ap) {
    if (!reported(set, ap)) set.missing_aps.push_back(ap);
    return true;
  });
  ++(set.missing_aps.empty() ? counters_.complete_sets : counters_.partial_sets);
  device_state::handed_on h{.key = config_.key == align_key::sequence ? static_cast<double>(set.sequence) : set.time_s,
                            .when_s = now_s, .aps = {}, .reported = set.reports.size()};
  h.aps.reserve(set.reports.size() + set.missing_aps.size());
  for (const auto& r : set.reports) h.aps.push_back(r.ap);
  h.aps.insert(h.aps.end(), set.missing_aps.begin(), set.missing_aps.end());
  d.recent.push_back(std::move(h));
  out.push_back(std::move(set));
}

void report_aligner::add(device_report r, double now_s, std::vector<aligned_set>& out) {
  ++counters_.reports;
  if (!config_.aps.empty() && std::find(config_.aps.begin(), config_.aps.end(), r.ap) == config_.aps.end()) {
    ++counters_.other_aps;
    return;
  }
  last_heard_s_[r.ap] = now_s;
  auto it = devices_.find(r.device);
  if (it == devices_.end()) {
    if (devices_.size() >= static_cast<std::size_t>(config_.max_devices)) {
      ++counters_.dropped_devices;
      return;
    }
    it = devices_.emplace(r.device, device_state{}).first;
  }
  auto& d = it->second;
  d.last_heard_s = now_s;
  // The set it belongs to: its sequence number, or the nearest capture time within the window.
  auto open = d.open.end();
  if (config_.key == align_key::sequence) {
    open = std::find_if(d.open.begin(), d.open.end(), [&](const aligned_set& o) { return o.sequence == r.sequence; });
  } else {
    double best = config_.time_window_s;
    for (auto it2 = d.open.begin(); it2 != d.open.end(); ++it2) {
      const double gap = std::abs(it2->time_s - r.time_s);
      if (gap <= best) {
        best = gap;
        open = it2;
      }
    }
  }
  if (open == d.open.end()) {
    if (const auto* h = already_handed_on(d, r, now_s)) {
      const auto at = static_cast<std::size_t>(std::find(h->aps.begin(), h->aps.end(), r.ap) - h->aps.begin());
      if (at < h->reported) {
        ++counters_.duplicates;
      } else {
        ++counters_.late;
        counters_.late_unexpected += at == h->aps.size();  // not even missing: the packet did not wait for it
      }
      return;
    }
    if (d.open.size() >= static_cast<std::size_t>(config_.max_open_sets)) {
      ++counters_.evicted_sets;
      hand_on(d, 0, now_s, out);  // the oldest
    }
    aligned_set o;
    o.device = r.device;
    o.sequence = r.sequence;
    o.time_s = r.time_s;
    o.first_arrival_s = now_s;
    d.open.push_back(std::move(o));
    open = d.open.end() - 1;
  } else if (reported(*open, r.ap)) {
    ++counters_.duplicates;
    return;
  }
  open->time_s = std::min(open->time_s, r.time_s);
  open->reports.push_back(std::move(r));
  // Once per report: no list of the expected APs is built.
  const bool complete = all_expected_aps(now_s, [&](const std::string& ap) { return reported(*open, ap); });
  if (complete) hand_on(d, static_cast<std::size_t>(open - d.open.begin()), now_s, out);
}

void report_aligner::expire(double now_s, std::vector<aligned_set>& out) {
  for (auto it = devices_.begin(); it != devices_.end();) {
    auto& d = it->second;
    for (std::size_t i = 0; i < d.open.size();) {
      if (now_s - d.open[i].first_arrival_s >= config_.wait_s) {
        hand_on(d, i, now_s, out);
      } else {
        ++i;
      }
    }
    it = d.open.empty() && now_s - d.last_heard_s > config_.device_timeout_s ? devices_.erase(it) : std::next(it);
  }
}

void report_aligner::flush(double now_s, std::vector<aligned_set>& out) {
  for (auto& [device, d] : devices_) {
    while (!d.open.empty()) hand_on(d, 0, now_s, out);
  }
}

}  // namespace csipos::live
