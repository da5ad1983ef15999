// SPDX-License-Identifier: MIT
// csipos fusion-service --site S [--method gauss|prob --grid-from TRAIN.h5|nn --nn-weights W.h5] [MQTT options] [--aps AP1 AP2 ...] [--align sequence|time]
//                       [--no-track] [--positions-out F.jsonl] [--idle-exit S]
// The paper's central processor, live: subscribes to csipos/v1/<site>/reports/#,
// aligns each device's reports across APs, fuses them, tracks the device and publishes
// csipos/v1/<site>/positions/<device> (QoS 1). Bad messages are counted, never fatal; SIGTERM
// or SIGINT flushes the packets in flight, waits for the broker's acknowledgements and exits 0.
#include "commands.h"
#include "field_options.h"
#include "repeat_limiter.h"
#include "csipos/core/best_effort_output.h"
#include "csipos/core/error.h"
#include "csipos/core/stop_request.h"
#include "csipos/io/file_lock.h"
#include "csipos/io/output_path.h"
#include "csipos/io/text_file.h"
#include "csipos/io/dataset.h"
#include "csipos/pipeline/fusion_calibration_file.h"
#include "csipos/io/fusion_weights_file.h"
#include "csipos/grid/grid_fingerprint.h"
#include "csipos/pipeline/grid_spec.h"
#include "csipos/live/map_server.h"
#include "csipos/live/mqtt_client.h"
#include "csipos/live/position_fix.h"
#include "csipos/fusion/position_tracker.h"
#include "csipos/live/report_aligner.h"
#include "csipos/live/report_message.h"
#include "csipos/live/fusion_service.h"
#include "csipos/core/host_port.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <ranges>
#include <set>

namespace csipos::app {

namespace {

// Averaging needs only the means, so it runs on networks of different grids; their means are in
// one frame only if the networks are of one room.
constexpr const char* mixed_grids_why =
    "another --grid of this room is fine; another room's network (check each agent's --model) gives means in that room's frame";

struct service_options {
  live::fusion_service_config service;
  live::mqtt_config mqtt;
  double variance_floor_m2 = fusion::default_variance_floor_m2;
  std::string positions_out;
  double idle_exit_s = 0.0;
  double stats_every_s = 0.0;
  std::string http;   // the live map page's HOST:PORT; empty: none
  std::string floor;  // a dataset whose target area and APs the page draws
  std::string grid_from;   // prob: the training dataset the maps' grid was made on
  pipeline::grid_spec grid;  // prob: the grid, as given to csipos train
  std::string nn_weights;    // nn: csipos fuse --method nn --save-weights's file
  std::string calibration;   // the rule's calibration: csipos fuse --save-calibration's file
};

// NN fusion's layer from its file, its slots the receivers the agents' reports name (the file's
// slots are distinct). `aps` (--aps) must hold every slot's AP, or those maps would never come.
live::nn_layer load_nn_layer(const std::string& path, const std::vector<std::string>& aps) {
  auto w = io::read_fusion_weights_file(path);
  live::nn_layer nn{.layer = fusion::linear_fusion::from_weights(std::move(w.weights), w.num_dims, w.slots.size(), w.num_grid_points()),
                    .slots = {},
                    .residual_covariance = std::move(w.residual_covariance),
                    .grid_id = grid::grid_fingerprint(w.num_dims, w.grid_points)};
  for (const auto& s : w.slots) {
    if (!live::valid_name(s.ap)) raise("'{}': AP name '{}' cannot be an agent's (1..64 printable characters without '/', '+', '#')", path, s.ap);
    if (s.tx && *s.tx > 7) raise("'{}': {}: the reports carry TX antennas 0..7", path, label(s));
    if (!aps.empty() && std::find(aps.begin(), aps.end(), s.ap) == aps.end()) {
      usage("--aps {}: the NN fusion layer '{}' needs AP '{}' too", fmt::join(aps, " "), path, s.ap);
    }
  }
  nn.slots = std::move(w.slots);
  print_best_effort(stderr, "fusion-service: NN fusion layer '{}': {} maps ({}) on {} grid points (grid id {:016x}), fitted on '{}'; held-out MDE {:.2f} cm "
             "(averaging: {:.2f} cm)\n", path, nn.slots.size(), fmt::join(nn.slots | std::views::transform([](const receiver_id& s) { return label(s); }), "; "), w.num_grid_points(), nn.grid_id, w.source, 100 * w.validation_mde_m, 100 * w.averaging_mde_m);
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

// The floor the page draws and whose area judges the reports is the room the networks were
// trained in: another scenario or area than --grid-from's (the maps' room) is another room.
// (AP names are not compared: an agent may report under another name than its training data's.)
void check_one_room(const service_options& o) {
  if (o.floor.empty()) return;
  const io::dataset_reader floor(o.floor);
  const auto& f = floor.header();
  const auto same_room_as = [&](const std::string& what, const std::string& path) {
    const io::dataset_reader other(path);
    const auto& g = other.header();
    if (io::other_scenario(f.scenario, g.scenario) || io::other_area(f.area_min_m, f.area_max_m, g.area_min_m, g.area_max_m)) {
      raise("--floor '{}' (room '{}', area [{}] to [{}] m) is another room than {} '{}' (room '{}', area [{}] to [{}] m): "
            "the page and the reports' plausibility would use the wrong floor",
            o.floor, f.scenario, fmt::join(f.area_min_m, ", "), fmt::join(f.area_max_m, ", "), what, path, g.scenario,
            fmt::join(g.area_min_m, ", "), fmt::join(g.area_max_m, ", "));
    }
  };
  if (!o.grid_from.empty()) same_room_as("--grid-from", o.grid_from);
  if (!o.nn_weights.empty() && o.service.method == fusion::method::nn_fusion) {
    // The layer's grid lies in its training room's target area (a point outside the floor's by
    // more than rounding is another room's); its training data, where this machine has it, names
    // the room.
    const auto w = io::read_fusion_weights_file(o.nn_weights);
    const auto d = static_cast<std::size_t>(w.num_dims);
    if (f.area_min_m.size() == d && f.area_max_m.size() == d) {
      for (std::size_t i = 0; i < w.num_grid_points(); ++i) {
        for (std::size_t a = 0; a < d; ++a) {
          const double x = w.grid_points[i * d + a];
          if (x < f.area_min_m[a] - 0.01 || x > f.area_max_m[a] + 0.01) {
            raise("--floor '{}' (room '{}', area [{}] to [{}] m) is another room than the NN fusion layer '{}' (fitted on '{}'; its grid "
                  "point {} lies at {:.2f} m on axis {}, outside the floor): the page and the reports' plausibility would use the wrong floor",
                  o.floor, f.scenario, fmt::join(f.area_min_m, ", "), fmt::join(f.area_max_m, ", "), o.nn_weights, w.source, i, x, a);
          }
        }
      }
    }
    std::error_code ec;
    if (!w.source.empty() && std::filesystem::is_regular_file(w.source, ec)) same_room_as("the NN fusion layer's training data", w.source);
  }
  // An agent may report under another name than the floor's; the page then draws no AP for it.
  for (const auto& ap : o.service.align.aps) {
    if (std::none_of(f.aps.begin(), f.aps.end(), [&](const io::ap_info& a) { return a.name == ap; })) {
      print_best_effort(stderr, "fusion-service: note: --floor '{}' has no AP '{}' (of --aps; it has {}): the page draws no AP for it\n",
                        o.floor, ap, fmt::join(f.aps | std::views::transform([](const io::ap_info& a) { return a.name; }), ", "));
    }
  }
}

// --http HOST:PORT, checked before anything starts; nullopt without --http.
std::optional<live::map_server_config> map_config(const service_options& o) {
  if (o.http.empty()) return std::nullopt;  // --floor alone still gives the reports' plausibility area
  const auto address = parse_host_port(o.http);
  if (!address) usage("--http '{}': must be HOST:PORT, e.g. 0.0.0.0:8080", o.http);
  if (address->host.empty()) usage("--http '{}': give the host too: 0.0.0.0:{} (every interface) or 127.0.0.1:{} (this machine)", o.http, address->port, address->port);
  live::map_server_config c;
  c.host = address->host;
  c.port = address->port;
  return c;
}

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// The service's outputs: MQTT (QoS 1), the map page, and the lines --positions-out writes.
class service_outputs : public live::position_publisher {
 public:
  service_outputs(live::mqtt_client& client, bool keep_lines) : client_(client), keep_lines_(keep_lines) {}
  /// The map page, once it serves (before the first publish).
  void set_map(live::map_server* map) { map_ = map; }
  void publish(const live::position_fix& fix, const std::string& message) override {
    client_.publish(live::position_topic(fix.site, fix.device),
                    std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(message.data()), message.size()), 1);
    if (map_ != nullptr) map_->push(fix.device, message);
    if (keep_lines_) lines_ += message + "\n";
    last_s_ = now_s();
  }
  const std::string& lines() const { return lines_; }
  std::optional<double> last_s() const { return last_s_; }

 private:
  live::mqtt_client& client_;
  live::map_server* map_ = nullptr;
  bool keep_lines_;
  std::string lines_;  // kept until exit: for tests and scripts
  std::optional<double> last_s_;
};

void run(const service_options& o) {
  ignore_sigpipe();  // a closed stderr loses log lines, not the service
  auto sc = o.service;  // the site's area is added below
  if (!live::valid_name(sc.site)) usage("--site '{}': 1..64 printable characters without '/', '+', '#' or spaces", sc.site);
  check_one_room(o);  // before any work: the floor and the maps' grid of one room
  const auto method = sc.method;
  const auto reads = fusion::reads(method);
  // Probability conflation multiplies the maps themselves: the service needs their grid, made
  // as csipos train made it (the same dataset and --grid options). NN fusion's layer comes with
  // its grid.
  std::optional<grid::grid> maps_grid;
  std::optional<live::nn_layer> nn;
  if (reads.grid) {
    if (o.grid_from.empty()) usage("--method {} fuses the maps: give --grid-from TRAIN.h5 (and the --grid options of csipos train)", fusion::to_string(method));
    const io::dataset_reader reader(o.grid_from);
    maps_grid = pipeline::make_grid(o.grid, reader.header(), reader.read_positions());
  } else if (!o.grid_from.empty()) {
    usage("--grid-from is for --method prob (NN fusion's weights carry their grid; the others fuse the maps' moments)");
  }
  if (reads.weights) {
    if (o.nn_weights.empty()) usage("--method nn needs --nn-weights W.h5 (csipos fuse --method nn --save-weights W.h5 writes it)");
    nn = load_nn_layer(o.nn_weights, sc.align.aps);
  } else if (!o.nn_weights.empty()) {
    usage("--nn-weights is for --method nn");
  }
  // The grid the maps are fused on, by its id: the agents' reports must carry the same.
  if (maps_grid) {
    sc.maps_grid_id = grid::grid_fingerprint(*maps_grid);
    print_best_effort(stderr, "fusion-service: {} fusion on the maps' grid of {} points (grid id {:016x}, from '{}' and {})\n",
                      fusion::to_string(method), maps_grid->size(), sc.maps_grid_id, o.grid_from,
                      o.grid.file.empty() ? std::string("the --grid options") : fmt::format("--grid-file '{}'", o.grid.file));
  } else if (nn) {
    sc.maps_grid_id = nn->grid_id;
  }
  std::optional<fusion::rule_calibration> calibration;
  if (!o.calibration.empty()) {
    const auto f = pipeline::read_fusion_calibration_file(o.calibration);
    if (f.calibration.rule != method) {
      usage("--calibration '{}' is of {} ({}); this service fuses with {}: fit it with --method {} (csipos fuse --save-calibration)",
            o.calibration, fusion::paper_label(f.calibration.rule), fusion::to_string(f.calibration.rule), fusion::paper_label(method),
            fusion::to_string(method));
    }
    if (f.calibration.rule == fusion::method::probability_conflation && f.calibration.temperature != 1.0) {
      usage("--calibration '{}' is of probability conflation tempered at T = {:g}; the service conflates untempered (T = 1)",
            o.calibration, f.calibration.temperature);
    }
    const auto& c = f.calibration.calibration;
    print_best_effort(stderr,
                      "fusion-service: covariances of fixes of {} calibrated by '{}' ({} held-back rows of '{}'; covariance x {:.3g}, "
                      "calibrated 95 % ellipse x {:.3g} of its Gaussian one){}\n",
                      fmt::join(f.calibration.receivers | std::views::transform([](const receiver_id& r) { return label(r); }), "; "),
                      o.calibration, c.num_rows, f.source, c.variance_scale, c.ellipse_scales()[2],
                      sc.no_track ? "" : "; the tracked positions state the tracker's covariance");
    calibration = f.calibration;
  }
  auto context = nn ? nn->context() : fusion::fuse_context{};
  if (maps_grid) context.grid = &*maps_grid;
  context.variance_floor_m2 = o.variance_floor_m2;
  validate_as_options(sc.align, "aligner_config");
  validate_as_options(sc.track, "tracker_config");
  // Written at exit: never over a file the service reads, nor one another instance writes (two
  // partitions given one --positions-out would each replace the other's at exit).
  std::optional<io::output_lock> positions_lock;
  if (!o.positions_out.empty()) {
    std::vector<std::filesystem::path> inputs;
    for (const auto& f : {o.floor, o.grid_from, o.grid.file, o.nn_weights, o.calibration, o.mqtt.password_file, o.mqtt.tls_ca_file}) {
      if (!f.empty()) inputs.emplace_back(f);
    }
    io::check_output_path(o.positions_out, inputs, io::output_kind::position_lines);
    positions_lock.emplace(o.positions_out);
  }
  auto mqtt = o.mqtt;
  validate_as_options(mqtt, "mqtt_config");
  const auto part = sc.part;
  const auto page = map_config(o);
  const auto floor = floor_of(sc.site, o.floor);  // read before the broker: a bad file fails at once
  // The site's area, for the reports' plausibility: the floor's target area, else the maps' grid.
  if (!floor.area_min_m.empty()) {
    sc.area_min_m = floor.area_min_m;
    sc.area_max_m = floor.area_max_m;
  } else if (const grid::grid* g = maps_grid ? &*maps_grid : nullptr; g != nullptr && !g->points.empty()) {
    const auto dims = static_cast<std::size_t>(g->num_dims);
    sc.area_min_m.assign(dims, std::numeric_limits<double>::infinity());
    sc.area_max_m.assign(dims, -std::numeric_limits<double>::infinity());
    for (std::size_t k = 0; k < g->points.size(); ++k) {
      sc.area_min_m[k % dims] = std::min(sc.area_min_m[k % dims], g->points[k]);
      sc.area_max_m[k % dims] = std::max(sc.area_max_m[k % dims], g->points[k]);
    }
  }
  // Each instance its own session (one id would make the broker drop the other).
  if (mqtt.client_id.empty()) {
    mqtt.client_id = part.count > 1 ? fmt::format("csipos-fusion-{}-{}of{}", sc.site, part.index, part.count)
                                    : fmt::format("csipos-fusion-{}", sc.site);
  }
  std::unique_ptr<live::fusion_service> service;  // made once the outputs exist; the handler waits for it
  std::atomic<live::fusion_service*> ready{nullptr};
  std::optional<double> first_report;
  std::mutex first_mutex;
  repeat_limiter repeats;  // a connection lost every second is said every 30 s
  live::mqtt_client client(
      mqtt,
      [&](std::string_view topic, std::span<const std::uint8_t> payload) {
        const double t = now_s();
        {
          const std::lock_guard lock(first_mutex);
          if (!first_report) first_report = t;
        }
        if (auto* s = ready.load()) s->receive(topic, payload, t);
      },
      [&](live::mqtt_client::event what, std::string_view reason) {
        if (what == live::mqtt_client::event::subscription_refused) return void(print_best_effort(stderr, "fusion-service: broker: {}\n", reason));
        if (auto* s = ready.load()) s->set_connected(what == live::mqtt_client::event::connected);
        if (what == live::mqtt_client::event::lost) {
          if (auto line = fmt::format("fusion-service: broker: {}; reconnecting (packets wait meanwhile)", reason); repeats.admit(line)) {
            print_best_effort(stderr, "{}\n", line);
          }
        }
      });
  for (const auto& w : client.warnings()) print_best_effort(stderr, "fusion-service: {}\n", w);
  // The service exists before the connection: a persistent session's queued reports arrive as
  // soon as the broker has the client back, before any subscription.
  service_outputs outputs(client, !o.positions_out.empty());
  service = std::make_unique<live::fusion_service>(sc, context, nn ? nn->slots : std::vector<receiver_id>{}, outputs, calibration);
  ready.store(service.get());
  client.connect();
  // After the broker answered: an error before it leaves no server behind.
  const auto map = page ? std::make_unique<live::map_server>(*page, floor) : nullptr;
  outputs.set_map(map.get());
  const auto filter = fmt::format("csipos/v1/{}/reports/#", sc.site);
  client.subscribe(filter, 1);
  install_stop_request_handlers();
  print_best_effort(stderr, "fusion-service: site '{}', rule: {}{}{}, listening on {}:{} ({})\n", sc.site, fusion::paper_label(method),
             sc.no_track ? "" : " + tracking", part.count > 1 ? fmt::format(", devices of partition {} of {}", part.index, part.count) : "",
             mqtt.host, mqtt.port, filter);
  if (map) print_best_effort(stderr, "fusion-service: live map on http://{}:{}/\n", page->host, map->port());

  std::vector<std::string> expected;
  const double start = now_s();
  double last_stats = start;
  const double tick = std::min(0.05, std::max(0.001, sc.align.wait_s / 4));
  double last_reasons = start;
  std::set<std::string> said;  // reasons already told
  while (!stop_requested()) {
    service->wait_for_reports(tick);
    service->step(now_s());
    const double now = now_s();
    if (const auto e = service->expected_aps(now); e != expected) {
      if (!expected.empty()) {
        if (e.empty()) {
          print_best_effort(stderr, "fusion-service: now fusing no AP: none reported within --ap-timeout {:g} s (was {})\n",
                            sc.align.ap_timeout_s, fmt::join(expected, ", "));
        } else {
          print_best_effort(stderr, "fusion-service: now fusing {} AP(s): {} (was {})\n", e.size(), fmt::join(e, ", "), fmt::join(expected, ", "));
        }
      }
      expected = e;
    }
    if (o.stats_every_s > 0 && now - last_stats >= o.stats_every_s) {
      print_best_effort(stderr, "fusion-service: {}\n", live::summary(service->counters()));
      last_stats = now;
    }
    // Why packets are not fused or reports are rejected, the first time each reason comes up:
    // a service that fuses nothing must not keep it to its exit line.
    if (now - last_reasons >= 0.5) {
      const auto c = service->counters();
      for (const auto& [why, n] : c.not_fused) {
        if (said.insert("f" + why).second) print_best_effort(stderr, "fusion-service: cannot fuse {} packet(s) so far: {}\n", n, why);
      }
      for (const auto& [why, n] : c.rejected) {
        if (said.insert("r" + why).second) print_best_effort(stderr, "fusion-service: rejected {} report(s) so far: {}\n", n, why);
      }
      if (c.aligner.late_unexpected > 0 && said.insert("late unexpected").second) {
        print_best_effort(stderr, "fusion-service: warning: {} report(s) so far of an AP not yet heard when their packet was fused "
                                  "(fused without it, as if every AP had reported){}\n",
                          c.aligner.late_unexpected, sc.align.aps.empty() ? ": give --aps to wait for every AP from the start" : "");
      }
      if (c.mixed_grids > 0 && said.insert("mixed grids").second) {
        print_best_effort(stderr, "fusion-service: warning: {} position(s) so far average networks on different grids: {}\n",
                          c.mixed_grids, mixed_grids_why);
      }
      last_reasons = now;
    }
    if (o.idle_exit_s > 0 && now - service->last_activity_s().value_or(start) >= o.idle_exit_s) break;
  }
  // Shutdown: what arrived, then every packet still waiting, then the broker's acknowledgements.
  service->finish(now_s());
  const bool drained = client.drain(5.0);
  client.disconnect();
  ready.store(nullptr);
  if (!o.positions_out.empty()) io::write_text_file(o.positions_out, outputs.lines());
  const auto c = service->counters();
  std::string notes;
  for (const auto& [why, n] : c.not_fused) notes += fmt::format("; {} packets not fused: {}", n, why);
  if (c.averaged > 0) notes += fmt::format("; {} packets averaged (NN fusion lacked one of its maps)", c.averaged);
  if (c.mixed_grids > 0) notes += fmt::format("; {} positions averaged networks on different grids", c.mixed_grids);
  if (c.unused_maps > 0) notes += fmt::format("; {} maps of an (AP, TX) the NN fusion layer has no slot for, left out", c.unused_maps);
  if (c.out_of_order > 0) notes += fmt::format("; {} fixes older than their track's last (passed through untracked)", c.out_of_order);
  if (client.refused_publishes() > 0) notes += fmt::format("; {} positions refused by the broker", client.refused_publishes());
  if (client.handler_failures() > 0) notes += fmt::format("; {} messages failed in the handler", client.handler_failures());
  if (!drained) notes += fmt::format("; {} not acknowledged by the broker", client.in_flight());
  if (part.count > 1) notes += fmt::format("; {} reports of other partitions' devices", c.other_partition);
  if (map && map->dropped() > 0) notes += fmt::format("; {} positions a slow map page missed", map->dropped());
  print_best_effort(stderr, "fusion-service: {}{}\n", live::summary(c), notes);
  const auto last_position = outputs.last_s();
  if (first_report && last_position && *last_position > *first_report) {
    const double span = *last_position - *first_report;
    print_best_effort(stderr, "fusion-service: first report to last position {:.3f} s: {:.0f} reports/s\n", span,
               static_cast<double>(c.aligner.reports) / span);
  }
}

}  // namespace

void add_fusion_service_command(CLI::App& app) {
  auto o = std::make_shared<service_options>();
  auto* cmd = add_sibling_subcommand(app, "fusion-service");
  cli_field_binder fields(*cmd);
  visit_fields(fields, o->service);
  cmd->get_option("--site")->required();
  cmd->add_option_function<std::string>(
         "--partition", [o](const std::string& text) { o->service.part = live::partition_from_string(text); },
         "K/N: this is instance K of N, fusing the devices that hash to K (scale-out)")
      ->check(CLI::Validator(
          [](std::string& text) -> std::string {
            try {
              live::partition_from_string(text);
              return {};
            } catch (const error& e) {
              return e.what();
            }
          },
          ""));
  visit_fields(fields, o->mqtt);
  cmd->add_option("--grid-from", o->grid_from, "--method prob: the dataset the networks were trained on (their grid is made from it)")
      ->check(CLI::ExistingFile);
  visit_fields(fields, o->grid);
  alternatives(*cmd, "--grid", "--grid-file");
  cmd->add_option("--nn-weights", o->nn_weights, "--method nn: the layer csipos fuse --method nn --save-weights wrote")
      ->check(CLI::ExistingFile);
  cmd->add_option("--calibration", o->calibration,
                  "the rule's covariance calibration (csipos fuse --save-calibration): fixes of its networks state calibrated "
                  "covariances and ellipses")
      ->check(CLI::ExistingFile);
  cmd->add_option("--variance-floor", o->variance_floor_m2, "Gaussian conflation's variance floor [m^2]")
      ->capture_default_str()->check(range_check({.min = 0.0, .min_open = true}));
  cmd->add_option("--positions-out", o->positions_out, "also write every published position to this file (JSON lines, at exit)")
      ->check(output_file_name());
  cmd->add_option("--idle-exit", o->idle_exit_s, "exit after this long without a report [s] (0: run until SIGTERM)")
      ->capture_default_str()->check(range_check({.min = 0.0}));
  cmd->add_option("--http", o->http, "serve the live map page on HOST:PORT (port 0: any free one, printed)");
  cmd->add_option("--floor", o->floor, "a dataset (the training data, say) whose target area the reports must lie in and which the map page draws, with its APs")
      ->check(CLI::ExistingFile);
  cmd->add_option("--stats-every", o->stats_every_s, "print the counters this often [s] (0: at exit only)")
      ->capture_default_str()->check(range_check({.min = 0.0}));
  cmd->callback([o, cmd] {
    // Options of a feature not in use: refused rather than silently without effect.
    const auto given = [&](const char* flag) { return cmd->count(flag) > 0; };
    if (!fusion::reads(o->service.method).grid && (given("--grid") || given("--grid-margin") || given("--grid-file"))) {
      usage("--grid, --grid-margin and --grid-file make the grid of --method prob (with --grid-from)");
    }
    if (o->service.align.key != live::align_key::time && given("--time-window")) usage("--time-window is for --align time");
    const auto m = o->service.method;
    if (given("--variance-floor") && m != fusion::method::gaussian_conflation && m != fusion::method::gaussian_conflation_full) {
      usage("--variance-floor raises the variances Gaussian conflation divides by: it is for --method gauss and gauss-full, not {}",
            fusion::to_string(m));
    }
    if (o->service.no_track && (given("--track-q") || given("--track-initial-speed") || given("--track-max-gap"))) {
      usage("--track-q, --track-initial-speed and --track-max-gap tune the tracker, which --no-track turns off");
    }
    if (given("--area-margin") && o->floor.empty() && o->grid_from.empty()) {
      usage("--area-margin widens the site's area, which --floor (or --grid-from) gives: give one");
    }
    run(*o);
  });
}

}  // namespace csipos::app
