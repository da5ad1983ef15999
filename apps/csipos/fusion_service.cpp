// SPDX-License-Identifier: MIT
// csipos fusion-service --site S [--method gauss|prob --grid-from TRAIN.h5|nn --nn-weights W.h5] [MQTT options] [--aps AP1 AP2 ...] [--align sequence|time]
//                       [--no-track] [--positions-out F.jsonl] [--idle-exit S]
// The paper's central processor, live: subscribes to csipos/v1/<site>/reports/#,
// aligns each device's reports across APs, fuses them, tracks the device and publishes
// csipos/v1/<site>/positions/<device> (QoS 1). Bad messages are counted, never fatal; SIGTERM
// or SIGINT flushes the packets in flight, waits for the broker's acknowledgements and exits 0.
#include "commands.h"
#include "field_options.h"
#include "csipos/core/error.h"
#include "csipos/core/stop_request.h"
#include "csipos/io/output_path.h"
#include "csipos/io/text_file.h"
#include "csipos/io/dataset.h"
#include "csipos/io/fusion_weights_file.h"
#include "csipos/pipeline/grid_spec.h"
#include "csipos/live/map_server.h"
#include "csipos/live/mqtt_client.h"
#include "csipos/live/position_fix.h"
#include "csipos/fusion/position_tracker.h"
#include "csipos/live/report_aligner.h"
#include "csipos/live/report_message.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <ranges>

namespace csipos::app {

namespace {

struct service_options {
  std::string site;
  std::string method = "gauss";
  live::mqtt_config mqtt;
  live::aligner_config align;
  fusion::tracker_config track;
  bool no_track = false;
  double variance_floor_m2 = fusion::default_variance_floor_m2;
  int queue = 10000;
  std::string positions_out;
  double idle_exit_s = 0.0;
  double stats_every_s = 0.0;
  std::string partition;  // "K/N": fuse only the devices whose name hashes to K of N instances
  std::string http;   // the live map page's HOST:PORT; empty: none
  std::string floor;  // a dataset whose target area and APs the page draws
  std::string grid_from;   // prob: the training dataset the maps' grid was made on
  pipeline::grid_spec grid;  // prob: the grid, as given to csipos train
  std::string nn_weights;    // nn: csipos fuse --method nn --save-weights's file
};

// NN fusion's layer from its file, its slots named as the agents' reports name their maps: a
// network of every TX antenna reports as TX 0 (its only estimate). `aps` (--aps) must hold every
// slot's AP, or those maps would never come.
live::nn_layer load_nn_layer(const std::string& path, const std::vector<std::string>& aps) {
  auto w = io::read_fusion_weights_file(path);
  live::nn_layer nn{.layer = fusion::linear_fusion::from_weights(std::move(w.weights), w.num_dims, w.slots.size(), w.num_grid_points()),
                    .slots = {},
                    .residual_covariance = std::move(w.residual_covariance)};
  for (const auto& slot : w.slots) {
    const live::nn_slot s{.ap = slot.ap, .tx = slot.tx.value_or(0)};
    if (!live::valid_name(s.ap)) raise("'{}': AP name '{}' cannot be an agent's (1..64 printable characters without '/', '+', '#')", path, s.ap);
    if (s.tx > 7) raise("'{}': AP '{}' TX {}: the reports carry TX antennas 0..7", path, s.ap, s.tx);
    if (std::find(nn.slots.begin(), nn.slots.end(), s) != nn.slots.end()) {
      raise("'{}': AP '{}' has a network of every TX antenna and one of TX 0; its reports cannot tell them apart", path, s.ap);
    }
    if (!aps.empty() && std::find(aps.begin(), aps.end(), s.ap) == aps.end()) {
      usage("--aps {}: the NN fusion layer '{}' needs AP '{}' too", fmt::join(aps, " "), path, s.ap);
    }
    nn.slots.push_back(s);
  }
  fmt::print(stderr, "fusion-service: NN fusion layer '{}': {} maps ({}) on {} grid points, fitted on '{}'; held-out MDE {:.2f} cm "
             "(averaging: {:.2f} cm)\n", path, nn.slots.size(), fmt::join(nn.slots | std::views::transform([](const auto& s) {
               return fmt::format("{} TX {}", s.ap, s.tx);
             }), ", "), w.num_grid_points(), w.source, 100 * w.validation_mde_m, 100 * w.averaging_mde_m);
  return nn;
}

// The page's floor: a dataset's target area and AP positions (the training data's, say).
live::map_site floor_of(const std::string& site, const std::string& dataset) {
  live::map_site m{.site = site, .area_min_m = {}, .area_max_m = {}, .aps = {}};
  if (dataset.empty()) return m;
  const io::dataset_reader reader(dataset);
  const auto& h = reader.header();
  m.area_min_m = h.area_min_m;
  m.area_max_m = h.area_max_m;
  for (const auto& ap : h.aps) m.aps.push_back({.name = ap.name, .position_m = ap.position_m});
  return m;
}

// --http HOST:PORT, checked before anything starts; nullopt without --http.
std::optional<live::map_server_config> map_config(const service_options& o) {
  if (o.http.empty()) {
    if (!o.floor.empty()) usage("--floor draws the live map page: give --http HOST:PORT too");
    return std::nullopt;
  }
  const auto colon = o.http.rfind(':');
  live::map_server_config c;
  try {
    if (colon == std::string::npos) throw std::invalid_argument("no port");
    c.host = o.http.substr(0, colon);
    std::size_t used = 0;
    c.port = std::stoi(o.http.substr(colon + 1), &used);
    if (used != o.http.size() - colon - 1 || c.port < 0 || c.port > 65535) throw std::invalid_argument("port");
  } catch (const std::exception&) {
    usage("--http '{}': must be HOST:PORT, e.g. 0.0.0.0:8080", o.http);
  }
  return c;
}

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// Reports decoded on the network thread wait here for the service loop; a full queue drops
// (counted) rather than grow without bound or stall the broker connection.
class report_queue {
 public:
  explicit report_queue(std::size_t capacity) : capacity_(capacity) {}
  void push(live::device_report r, double arrived_s) {
    {
      std::lock_guard lock(mutex_);
      if (items_.size() >= capacity_) {
        ++dropped_;
        return;
      }
      items_.emplace_back(std::move(r), arrived_s);
    }
    ready_.notify_one();
  }
  void reject(std::string_view reason) {
    std::lock_guard lock(mutex_);
    ++rejected_[std::string(reason)];
  }
  // Everything queued, waiting at most timeout_s for the first.
  std::deque<std::pair<live::device_report, double>> take(double timeout_s) {
    std::unique_lock lock(mutex_);
    ready_.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return !items_.empty(); });
    std::deque<std::pair<live::device_report, double>> out;
    out.swap(items_);
    return out;
  }
  std::uint64_t dropped() const {
    std::lock_guard lock(mutex_);
    return dropped_;
  }
  std::map<std::string, std::uint64_t> rejected() const {
    std::lock_guard lock(mutex_);
    return rejected_;
  }

 private:
  std::size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<std::pair<live::device_report, double>> items_;
  std::uint64_t dropped_ = 0;
  std::map<std::string, std::uint64_t> rejected_;
};

std::string summary(const live::aligner_counters& c, const report_queue& q, std::uint64_t published) {
  std::uint64_t rejected = 0;
  std::string reasons;
  for (const auto& [why, n] : q.rejected()) {
    rejected += n;
    reasons += fmt::format("{}{}: {}", reasons.empty() ? "" : ", ", why, n);
  }
  return fmt::format("{} reports decoded, {} rejected{}; {} packets ({} with every AP, {} missing some), {} late, {} duplicates, "
                     "{} dropped (queue full), {} of devices beyond --max-devices, {} packets handed on early (--max-open); "
                     "{} positions published",
                     c.reports + q.dropped(), rejected, reasons.empty() ? "" : " (" + reasons + ")", c.complete_sets + c.partial_sets,
                     c.complete_sets, c.partial_sets, c.late, c.duplicates, q.dropped(), c.dropped_devices, c.evicted_sets, published);
}

void run(const service_options& o) {
  if (!live::valid_name(o.site)) usage("--site '{}': 1..64 printable characters without '/', '+', '#' or spaces", o.site);
  const auto method = fusion::method_from_string(o.method);
  // Probability conflation multiplies the maps themselves: the service needs their grid, made
  // as csipos train made it (the same dataset and --grid options). NN fusion's layer comes with
  // its grid.
  std::optional<grid::grid> maps_grid;
  std::optional<live::nn_layer> nn;
  if (fusion::reads(method).grid) {
    if (o.grid_from.empty()) usage("--method {} fuses the maps: give --grid-from TRAIN.h5 (and the --grid options of csipos train)", o.method);
    const io::dataset_reader reader(o.grid_from);
    maps_grid = pipeline::make_grid(o.grid, reader.header(), reader.read_positions());
  } else if (!o.grid_from.empty()) {
    usage("--grid-from is for --method prob (NN fusion's weights carry their grid; the others fuse the maps' moments)");
  }
  if (fusion::reads(method).weights) {
    if (o.nn_weights.empty()) usage("--method nn needs --nn-weights W.h5 (csipos fuse --method nn --save-weights W.h5 writes it)");
    nn = load_nn_layer(o.nn_weights, o.align.aps);
  } else if (!o.nn_weights.empty()) {
    usage("--nn-weights is for --method nn");
  }
  const bool with_maps = fusion::reads(method).maps;
  auto context = nn ? nn->context() : fusion::fuse_context{.grid = maps_grid ? &*maps_grid : nullptr};
  context.variance_floor_m2 = o.variance_floor_m2;
  live::validate(o.align);
  fusion::validate(o.track);
  if (o.queue < 1) usage("--queue {}; must be >= 1", o.queue);
  if (!o.positions_out.empty()) io::check_output_path(o.positions_out, {});
  auto mqtt = o.mqtt;

  // Scale-out: N instances each take the devices that hash to their K. MQTT 5 shared
  // subscriptions split messages, not devices, so a packet's reports from several APs would land
  // on different instances; every instance reads every report and fuses its share instead.
  std::uint32_t part = 0, parts = 1;
  if (!o.partition.empty()) {
    unsigned k = 0, n = 0;
    char tail = 0;
    if (std::sscanf(o.partition.c_str(), "%u/%u%c", &k, &n, &tail) != 2 || n < 1 || n > 1024 || k >= n) {
      usage("--partition '{}': must be K/N with 0 <= K < N <= 1024, e.g. 0/2", o.partition);
    }
    part = k, parts = n;
  }
  std::atomic<std::uint64_t> other_partition{0};
  const auto page = map_config(o);
  const auto floor = floor_of(o.site, o.floor);  // read before the broker: a bad file fails at once
  // Each instance its own session (one id would make the broker drop the other).
  if (mqtt.client_id.empty()) {
    mqtt.client_id = parts > 1 ? fmt::format("csipos-fusion-{}-{}of{}", o.site, part, parts) : fmt::format("csipos-fusion-{}", o.site);
  }
  report_queue queue(static_cast<std::size_t>(o.queue));
  std::atomic<bool> connected{true};
  live::mqtt_client client(
      mqtt,
      [&](std::string_view topic, std::span<const std::uint8_t> payload) {
        auto got = live::decode_report_on_topic(topic, payload);
        if (!got.report) return queue.reject(got.reject_reason);
        if (got.report->site != o.site) return queue.reject("site differs from the service's");
        if (parts > 1 && live::device_partition(got.report->device, parts) != part) return void(++other_partition);
        // Without prob the fusion uses the moments only: maps (up to 2 MB a report) would only fill the queue.
        if (!with_maps) {
          for (auto& t : got.report->tx) std::vector<float>().swap(t.map);
        }
        queue.push(std::move(*got.report), now_s());
      },
      [&](live::mqtt_client::event what, std::string_view reason) {
        if (what == live::mqtt_client::event::subscription_refused) return void(fmt::print(stderr, "fusion-service: broker: {}\n", reason));
        connected.store(what == live::mqtt_client::event::connected);
        if (what == live::mqtt_client::event::lost) {
          fmt::print(stderr, "fusion-service: broker: {}; reconnecting (packets wait meanwhile)\n", reason);
        }
      });
  client.connect();
  // After the broker answered: an error before it leaves no server behind.
  const auto map = page ? std::make_unique<live::map_server>(*page, floor) : nullptr;
  const auto filter = fmt::format("csipos/v1/{}/reports/#", o.site);
  client.subscribe(filter, 1);
  install_stop_request_handlers();
  fmt::print(stderr, "fusion-service: site '{}', {} fusion{}{}, listening on {}:{} ({})\n", o.site, fusion::paper_label(method),
             o.no_track ? "" : " + tracking", parts > 1 ? fmt::format(", devices of partition {} of {}", part, parts) : "", mqtt.host,
             mqtt.port, filter);
  if (map) fmt::print(stderr, "fusion-service: live map on http://{}:{}/\n", o.http.substr(0, o.http.rfind(':')), map->port());

  live::report_aligner aligner(o.align);
  struct track {
    fusion::position_tracker tracker;
    double last_update_s = 0.0;  // service clock
  };
  std::map<std::string, track> trackers;
  std::map<std::string, std::uint64_t> failed;  // packets that could not be fused, by reason
  std::vector<std::string> positions;  // JSON lines for --positions-out (kept until exit: for tests and scripts)
  std::uint64_t published = 0, out_of_order = 0;
  std::uint64_t averaged = 0, unused_maps = 0;  // NN fusion: packets without one of its maps; maps it has no slot for
  std::vector<std::string> expected;
  double last_report = now_s(), last_stats = now_s(), last_prune = now_s();
  // The aligner's clock stands still while the broker is away: the reports queued at the
  // agents arrive after it returns, and a packet must not give up on its APs meanwhile.
  double paused_s = 0.0, last_tick = now_s();
  std::optional<double> first_report, last_position;  // for the throughput line at exit
  const double tick = std::min(0.05, std::max(0.001, o.align.wait_s / 4));
  const auto publish_one = [&](const live::aligned_set& set) {
    auto fix = live::fuse_set(set, method, context, nn ? std::span<const live::nn_slot>(nn->slots) : std::span<const live::nn_slot>());
    averaged += fix.rule != method;
    unused_maps += static_cast<std::uint64_t>(fix.num_unused_maps);
    if (!o.no_track) {
      // One clock per device: capture times with --align time (the APs' clocks agree), else
      // when the packet's first report arrived here (the APs' clocks may not).
      const double t = o.align.key == live::align_key::time ? fix.time_s : set.first_arrival_s;
      auto it = trackers.find(set.device);
      if (it == trackers.end() || it->second.tracker.num_dims() != fix.dims) {
        it = trackers.insert_or_assign(set.device, track{fusion::position_tracker(o.track, fix.dims), 0.0}).first;
      }
      it->second.last_update_s = now_s() - paused_s;
      const auto d = static_cast<std::size_t>(fix.dims);
      const auto step = it->second.tracker.update(t, std::span<const double>(fix.fused.data(), d),
                                                  std::span<const double>(fix.covariance.data(), d * d),
                                                  std::span<double>(fix.position.data(), d), std::span<double>(fix.covariance.data(), d * d));
      fix.tracked = step == fusion::track_step::continued;
      out_of_order += step == fusion::track_step::out_of_order;
    }
    const auto text = live::encode_position(fix);
    client.publish(live::position_topic(o.site, fix.device),
                   std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()), 1);
    ++published;
    if (map) map->push(fix.device, text);
    if (!o.positions_out.empty()) positions.push_back(text);
  };
  const auto publish_sets = [&](std::vector<live::aligned_set>& sets) {
    for (const auto& set : sets) {
      // A packet that cannot be fused (its APs disagree on the dimensions) is counted, not fatal.
      try {
        publish_one(set);
      } catch (const error& e) {
        ++failed[e.what()];
      }
    }
    if (!sets.empty()) last_position = now_s();
    sets.clear();
  };
  std::vector<live::aligned_set> sets;
  while (!stop_requested()) {
    auto batch = queue.take(tick);
    const double now = now_s();
    if (!connected.load()) {
      paused_s += now - last_tick;
      last_report = now;  // an outage is not idleness (--idle-exit)
    }
    last_tick = now;
    const double clock = now - paused_s;
    if (!batch.empty()) {
      last_report = now;
      if (!first_report) first_report = batch.front().second;
    }
    for (auto& [report, arrived] : batch) aligner.add(std::move(report), arrived - paused_s, sets);
    aligner.expire(clock, sets);
    publish_sets(sets);
    if (const auto e = aligner.expected_aps(clock); e != expected) {
      if (!expected.empty()) {
        fmt::print(stderr, "fusion-service: now fusing {} AP(s): {} (was {})\n", e.size(), fmt::join(e, ", "), fmt::join(expected, ", "));
      }
      expected = e;
    }
    if (now - last_prune >= 1.0) {  // trackers of devices silent as long as the aligner forgets them
      std::erase_if(trackers, [&](const auto& t) { return clock - t.second.last_update_s > o.align.device_timeout_s; });
      last_prune = now;
    }
    if (o.stats_every_s > 0 && now - last_stats >= o.stats_every_s) {
      fmt::print(stderr, "fusion-service: {}\n", summary(aligner.counters(), queue, published));
      last_stats = now;
    }
    if (o.idle_exit_s > 0 && now - last_report >= o.idle_exit_s) break;
  }
  // Shutdown: what arrived, then every packet still waiting, then the broker's acknowledgements.
  for (auto& [report, arrived] : queue.take(0.0)) aligner.add(std::move(report), arrived - paused_s, sets);
  aligner.flush(now_s() - paused_s, sets);
  publish_sets(sets);
  const bool drained = client.drain(5.0);
  client.disconnect();
  if (!o.positions_out.empty()) {
    std::string text;
    for (const auto& p : positions) text += p + "\n";
    io::write_text_file(o.positions_out, text);
  }
  std::string notes;
  for (const auto& [why, n] : failed) notes += fmt::format("; {} packets not fused: {}", n, why);
  if (averaged > 0) notes += fmt::format("; {} packets averaged (NN fusion lacked one of its maps)", averaged);
  if (unused_maps > 0) notes += fmt::format("; {} maps of an (AP, TX) the NN fusion layer has no slot for, left out", unused_maps);
  if (out_of_order > 0) notes += fmt::format("; {} fixes older than their track's last (passed through untracked)", out_of_order);
  if (client.refused_publishes() > 0) notes += fmt::format("; {} positions refused by the broker", client.refused_publishes());
  if (client.handler_failures() > 0) notes += fmt::format("; {} messages failed in the handler", client.handler_failures());
  if (!drained) notes += fmt::format("; {} not acknowledged by the broker", client.in_flight());
  if (parts > 1) notes += fmt::format("; {} reports of other partitions' devices", other_partition.load());
  if (map && map->dropped() > 0) notes += fmt::format("; {} positions a slow map page missed", map->dropped());
  fmt::print(stderr, "fusion-service: {}{}\n", summary(aligner.counters(), queue, published), notes);
  if (first_report && last_position && *last_position > *first_report) {
    const double span = *last_position - *first_report;
    fmt::print(stderr, "fusion-service: first report to last position {:.3f} s: {:.0f} reports/s\n", span,
               static_cast<double>(aligner.counters().reports) / span);
  }
}

}  // namespace

void add_fusion_service_command(CLI::App& app) {
  auto o = std::make_shared<service_options>();
  auto* cmd = add_sibling_subcommand(app, "fusion-service");
  cmd->add_option("--site", o->site, "the site whose reports to fuse (the topics' <site>)")->required();
  cmd->add_option("--method", o->method,
                  "avg, gauss (Gaussian conflation), gauss-full (with each map's full covariance) or prob (probability conflation "
                  "of the maps: agents with --maps, and --grid-from) or nn (NN fusion of the maps: agents with --maps, and --nn-weights)")
      ->capture_default_str();
  cli_field_binder fields(*cmd);
  visit_fields(fields, o->mqtt);
  cmd->add_option("--grid-from", o->grid_from, "--method prob: the dataset the networks were trained on (their grid is made from it)")
      ->check(CLI::ExistingFile);
  visit_fields(fields, o->grid);
  cmd->add_option("--nn-weights", o->nn_weights, "--method nn: the layer csipos fuse --method nn --save-weights wrote")
      ->check(CLI::ExistingFile);
  visit_fields(fields, o->align);
  visit_fields(fields, o->track);
  cmd->add_flag("--no-track", o->no_track, "publish each packet's fused position without the tracker");
  cmd->add_option("--variance-floor", o->variance_floor_m2, "Gaussian conflation's variance floor [m^2]")
      ->capture_default_str()->check(range_check({.min = 0.0, .min_open = true}));
  cmd->add_option("--queue", o->queue, "reports waiting to be fused at most (then dropped, counted)")->capture_default_str();
  cmd->add_option("--positions-out", o->positions_out, "also write every published position to this file (JSON lines, at exit)");
  cmd->add_option("--idle-exit", o->idle_exit_s, "exit after this long without a report [s] (0: run until SIGTERM)")
      ->capture_default_str()->check(range_check({.min = 0.0}));
  cmd->add_option("--partition", o->partition, "K/N: this is instance K of N, fusing the devices that hash to K (scale-out)");
  cmd->add_option("--http", o->http, "serve the live map page on HOST:PORT (port 0: any free one, printed)");
  cmd->add_option("--floor", o->floor, "a dataset whose target area and AP positions the map draws (e.g. the training data)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--stats-every", o->stats_every_s, "print the counters this often [s] (0: at exit only)")
      ->capture_default_str()->check(range_check({.min = 0.0}));
  cmd->callback([o] { run(*o); });
}

}  // namespace csipos::app
