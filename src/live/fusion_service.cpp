// SPDX-License-Identifier: MIT
#include "csipos/live/fusion_service.h"

#include "csipos/core/error.h"
#include "csipos/core/fields.h"
#include "csipos/eval/variance_calibration.h"
#include "csipos/live/report_message.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <chrono>
#include <utility>

namespace csipos::live {
namespace {

// How often the trackers of silent devices are pruned [s].
constexpr double prune_every_s = 1.0;

// The total of counts by reason, and "why: n, why: n".
std::pair<std::uint64_t, std::string> by_reason(const std::map<std::string, std::uint64_t>& counts) {
  std::uint64_t total = 0;
  std::string reasons;
  for (const auto& [why, n] : counts) {
    total += n;
    reasons += fmt::format("{}{}: {}", reasons.empty() ? "" : ", ", why, n);
  }
  return {total, reasons};
}

// "; 950 covariances calibrated, 50 not (other receivers than it was fitted on: 50)", or nothing
// without a calibration.
std::string calibration_text(const fusion_service_counters& c) {
  const auto [not_calibrated, reasons] = by_reason(c.uncalibrated);
  if (c.calibrated + not_calibrated == 0) return {};
  return fmt::format("; {} covariances calibrated{}", c.calibrated,
                     not_calibrated > 0 ? fmt::format(", {} not ({})", not_calibrated, reasons) : std::string());
}

}  // namespace

partition partition_from_string(std::string_view text) {
  const auto slash = text.find('/');
  partition p;
  const auto number = [](std::string_view s, std::uint32_t& out) {
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
    return ec == std::errc() && end == s.data() + s.size() && !s.empty();
  };
  if (slash == std::string_view::npos || !number(text.substr(0, slash), p.index) || !number(text.substr(slash + 1), p.count) ||
      p.count < 1 || p.count > 1024 || p.index >= p.count) {
    raise("partition '{}': must be K/N with 0 <= K < N <= 1024, e.g. 0/2", text);
  }
  return p;
}

std::string to_string(const partition& p) { return fmt::format("{}/{}", p.index, p.count); }

void validate(const fusion_service_config& c) {
  if (!valid_name(c.site)) raise("fusion_service_config::site = '{}'; must be 1..64 printable characters without '/', '+', '#' or spaces", c.site);
  field_validator v("fusion_service_config");
  visit_fields(v, c);
  validate(c.align);
  fusion::validate(c.track);
  if (c.part.count < 1 || c.part.index >= c.part.count) raise("fusion_service_config::part = {}; must be K/N with K < N", to_string(c.part));
}

std::string summary(const fusion_service_counters& c) {
  const auto [rejected, reasons] = by_reason(c.rejected);
  const auto& a = c.aligner;
  return fmt::format("{} reports decoded, {} rejected{}; {} packets ({} with every AP, {} missing some), {} late{}, {} duplicates, "
                     "{}{} dropped (queue full), {} of devices beyond --max-devices, {} packets handed on early (--max-open); "
                     "{} positions published{}{}",
                     c.decoded, rejected, reasons.empty() ? "" : " (" + reasons + ")", a.complete_sets + a.partial_sets,
                     a.complete_sets, a.partial_sets, a.late,
                     a.late_unexpected > 0 ? fmt::format(" ({} of them of an AP not yet heard when their packet was fused)", a.late_unexpected)
                                           : std::string(),
                     a.duplicates,
                     a.other_aps > 0 ? fmt::format("{} of APs outside --aps, ", a.other_aps) : std::string(), c.queue_full,
                     a.dropped_devices, a.evicted_sets, c.published,
                     c.after_finish > 0 ? fmt::format("; {} reports arrived after shutdown began (not fused)", c.after_finish) : std::string(),
                     calibration_text(c));
}

fusion_service::fusion_service(fusion_service_config config, fusion::fuse_context context, std::vector<receiver_id> nn_slots,
                               position_publisher& out, std::optional<fusion::rule_calibration> calibration)
    : config_(std::move(config)),
      context_(context),
      nn_slots_(std::move(nn_slots)),
      calibration_(std::move(calibration)),
      out_(out),
      with_maps_(fusion::reads(config_.method).maps),
      aligner_(config_.align) {
  validate(config_);
  if (calibration_) {
    const auto& c = *calibration_;
    if (c.rule != config_.method) {
      raise("the calibration is of {} ({}); the service fuses with {} ({}): fit it with the service's rule (csipos fuse --method {} "
            "--save-calibration)", fusion::paper_label(c.rule), fusion::to_string(c.rule), fusion::paper_label(config_.method),
            fusion::to_string(config_.method), fusion::to_string(config_.method));
    }
    if (c.rule == fusion::method::probability_conflation && c.temperature != context_.conflation.temperature) {
      raise("the calibration is of probability conflation at temperature {:g}; the service tempers at {:g}", c.temperature,
            context_.conflation.temperature);
    }
    if (!c.calibration.fitted()) raise("the calibration is not fitted (0 rows)");
  }
}

void fusion_service::calibrate(const aligned_set& set, position_fix& fix) {
  if (!calibration_) return;
  const auto& c = *calibration_;
  std::vector<receiver_id> receivers;
  for (const auto& r : set.reports)
    for (std::size_t i = 0; i < r.tx.size(); ++i) receivers.push_back(r.receiver(i));
  const char* why = fix.rule != c.rule || fix.mixed_grids          ? "averaged, not fused with the calibrated rule"
                    : !fusion::fits_receivers(c, receivers)        ? "other receivers than it was fitted on"
                    : fix.inputs_calibrated != c.inputs_calibrated ? (c.inputs_calibrated ? "reports of uncalibrated networks"
                                                                                          : "reports of calibrated networks")
                                                                   : nullptr;
  if (why != nullptr) {
    ++fused_.uncalibrated[why];
    return;
  }
  eval::calibrate_covariance(c.calibration, std::span<double>(fix.covariance.data(), static_cast<std::size_t>(fix.dims * fix.dims)),
                             fix.dims);
  const auto scales = c.calibration.ellipse_scales();
  std::copy(scales.begin(), scales.end(), fix.ellipse_scales.begin());
  fix.covariance_kind = fix_covariance::calibrated;
  ++fused_.calibrated;
}

// Why a decoded report cannot be a network's estimate of this site (empty: it can be).
std::string fusion_service::implausible(const device_report& r) const {
  const auto& lo = config_.area_min_m;
  const auto& hi = config_.area_max_m;
  if (lo.empty() || lo.size() != hi.size()) return {};
  // A site's positions have its area's dimensions: a 3-D report on a 2-D floor is no position here.
  if (static_cast<std::size_t>(r.dims) != lo.size()) return "dimensions other than the site's area";
  const std::size_t d = lo.size();
  const double m = config_.area_margin_m;
  for (const auto& t : r.tx) {
    for (std::size_t a = 0; a < d; ++a) {
      if (t.mean[a] < lo[a] - m || t.mean[a] > hi[a] + m) return "mean outside the site's area by more than --area-margin";
      const double extent = hi[a] - lo[a] + 2 * m;
      if (t.covariance[a * static_cast<std::size_t>(r.dims) + a] > extent * extent) return "variance wider than the site's area";
    }
  }
  return {};
}

void fusion_service::receive(std::string_view topic, std::span<const std::uint8_t> payload, double arrived_s) {
  auto got = decode_report_on_topic(topic, payload);
  const std::lock_guard lock(mutex_);
  if (!got.report) {
    ++received_.rejected[std::string(got.reject_reason)];
    return;
  }
  // After the last flush a report would wait for nothing, its packet already handed on: counted,
  // so the decoded reports still add up.
  if (finished_) {
    ++received_.after_finish;
    return;
  }
  auto& r = *got.report;
  if (r.site != config_.site) {
    ++received_.rejected["site differs from the service's"];
    return;
  }
  if (with_maps_ && config_.maps_grid_id != 0 && r.grid_id != config_.maps_grid_id) {
    ++received_.rejected[r.grid_id == 0 ? "maps without a grid id (an agent before report version 2)"
                                        : "maps on another grid than the service's"];
    return;
  }
  if (const auto why = implausible(r); !why.empty()) {
    ++received_.rejected[why];
    return;
  }
  if (config_.part.count > 1 && device_partition(r.device, config_.part.count) != config_.part.index) {
    ++received_.other_partition;
    last_activity_s_ = arrived_s;  // the site's reports still flow: --idle-exit is for a silent site
    return;
  }
  ++received_.decoded;
  if (queue_.size() >= static_cast<std::size_t>(config_.queue)) {  // dropped rather than grow without bound
    ++received_.queue_full;
    return;
  }
  // Without a rule on maps the fusion uses the moments only: maps (up to 2 MB a report) would
  // only fill the queue.
  if (!with_maps_) {
    for (auto& t : r.tx) std::vector<float>().swap(t.map);
  }
  queue_.push_back({std::move(r), arrived_s});
  last_activity_s_ = arrived_s;  // a report to fuse: what --idle-exit waits for
  ready_.notify_one();
}

void fusion_service::set_connected(bool connected) {
  const std::lock_guard lock(mutex_);
  connected_ = connected;
}

void fusion_service::advance_clock(double now_s) {
  bool connected = true;
  {
    const std::lock_guard lock(mutex_);
    connected = connected_;
    if (!connected) last_activity_s_ = now_s;  // an outage is not idleness
  }
  if (last_step_s_ && !connected) paused_s_ += now_s - *last_step_s_;
  last_step_s_ = now_s;
}

void fusion_service::wait_for_reports(double timeout_s) {
  std::unique_lock lock(mutex_);
  ready_.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return !queue_.empty(); });
}

double fusion_service::align_queued(double now_s, std::vector<aligned_set>& sets) {
  std::deque<queued> batch;
  {
    const std::lock_guard lock(mutex_);
    batch.swap(queue_);
  }
  advance_clock(now_s);
  for (auto& q : batch) aligner_.add(std::move(q.report), q.arrived_s - paused_s_, sets);
  return now_s - paused_s_;
}

std::size_t fusion_service::step(double now_s) {
  std::vector<aligned_set> sets;
  const double clock = align_queued(now_s, sets);
  aligner_.expire(clock, sets);
  const auto before = fused_.published;
  publish_sets(sets, clock);
  if (now_s - last_prune_s_ >= prune_every_s) {  // the trackers of devices silent as long as the aligner forgets them
    std::erase_if(trackers_, [&](const auto& t) { return clock - t.second.last_update_s > config_.align.device_timeout_s; });
    last_prune_s_ = now_s;
  }
  return fused_.published - before;
}

std::size_t fusion_service::finish(double now_s) {
  {
    const std::lock_guard lock(mutex_);
    finished_ = true;
  }
  std::vector<aligned_set> sets;
  const double clock = align_queued(now_s, sets);
  aligner_.flush(clock, sets);
  const auto before = fused_.published;
  publish_sets(sets, clock);
  return fused_.published - before;
}

void fusion_service::publish_sets(std::vector<aligned_set>& sets, double clock_s) {
  for (const auto& set : sets) {
    try {  // a packet that cannot be fused (its APs disagree on the dimensions) is counted, not fatal
      auto fix = fuse_set(set, config_.method, context_, nn_slots_);
      fused_.averaged += fix.rule != config_.method;
      fused_.unused_maps += static_cast<std::uint64_t>(fix.num_unused_maps);
      fused_.mixed_grids += fix.mixed_grids;
      // A fix that is not finite would poison the device's track for good: never fed to it.
      const auto d = static_cast<std::size_t>(fix.dims);
      const auto finite = [](double v) { return std::isfinite(v); };
      if (!std::all_of(fix.fused.begin(), fix.fused.begin() + static_cast<std::ptrdiff_t>(d), finite) ||
          !std::all_of(fix.covariance.begin(), fix.covariance.begin() + static_cast<std::ptrdiff_t>(d * d), finite)) {
        ++fused_.not_fused["the fused position or covariance is not finite"];
        continue;
      }
      calibrate(set, fix);
      if (!config_.no_track) {
        // One clock per device: capture times with --align time (the APs' clocks agree), else
        // when the packet's first report arrived here (the APs' clocks may not).
        const double t = config_.align.key == align_key::time ? fix.time_s : set.first_arrival_s;
        auto it = trackers_.find(set.device);
        if (it == trackers_.end() || it->second.tracker.num_dims() != fix.dims) {
          it = trackers_.insert_or_assign(set.device, track{fusion::position_tracker(config_.track, fix.dims), 0.0}).first;
        }
        it->second.last_update_s = clock_s;
        const auto step = it->second.tracker.update(t, std::span<const double>(fix.fused.data(), d),
                                                    std::span<const double>(fix.covariance.data(), d * d),
                                                    std::span<double>(fix.position.data(), d), std::span<double>(fix.covariance.data(), d * d));
        fix.tracked = step == fusion::track_step::continued;
        if (fix.tracked) {  // the tracker's posterior: no calibration of its own here
          fix.covariance_kind = fix_covariance::tracked;
          fix.ellipse_scales = {1.0, 1.0, 1.0};
        }
        fused_.out_of_order += step == fusion::track_step::out_of_order;
      }
      out_.publish(fix, encode_position(fix));
      ++fused_.published;
    } catch (const error& e) {
      ++fused_.not_fused[e.what()];
    }
  }
  sets.clear();
}

std::vector<std::string> fusion_service::expected_aps(double now_s) const { return aligner_.expected_aps(now_s - paused_s_); }

std::optional<double> fusion_service::last_activity_s() const {
  const std::lock_guard lock(mutex_);
  return last_activity_s_;
}

fusion_service_counters fusion_service::counters() const {
  fusion_service_counters c = fused_;
  {
    const std::lock_guard lock(mutex_);
    c.decoded = received_.decoded;
    c.queue_full = received_.queue_full;
    c.other_partition = received_.other_partition;
    c.after_finish = received_.after_finish;
    c.rejected = received_.rejected;
  }
  c.aligner = aligner_.counters();
  return c;
}

}  // namespace csipos::live
