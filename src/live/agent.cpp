// SPDX-License-Identifier: MIT
#include "csipos/live/agent.h"

#include "csipos/core/error.h"
#include "csipos/core/fnv1a.h"
#include "csipos/eval/metrics.h"
#include "csipos/grid/grid_fingerprint.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>

namespace csipos::live {
namespace {

// The rows the agent's networks read: one AP - the one the networks were trained on, by its
// name there - on the models' OFDM grid and antennas. No other AP's CSI is kept or copied.
io::dataset_header one_ap_header(const std::vector<model::inference_model>& models, const std::vector<std::string>& files) {
  if (models.empty()) raise("no networks");
  const auto& m0 = models.front();
  for (std::size_t k = 0; k < models.size(); ++k) {
    const auto& m = models[k];
    if (!m.spec.input.ap) raise("'{}' stacks every AP's features; an agent runs one AP's networks", files[k]);
    if (*m.spec.input.ap != *m0.spec.input.ap || m.num_subcarriers != m0.num_subcarriers ||
        m.used_subcarriers != m0.used_subcarriers || m.subcarrier_spacing_hz != m0.subcarrier_spacing_hz || m.num_rx != m0.num_rx || m.num_tx != m0.num_tx ||
        m.grid.num_dims != m0.grid.num_dims) {
      raise("'{}' (AP '{}', W = {}, {} x {} antennas) and '{}' (AP '{}', W = {}, {} x {}) are not networks of one AP",
            files[0], *m0.spec.input.ap, m0.num_subcarriers, m0.num_rx, m0.num_tx, files[k], *m.spec.input.ap,
            m.num_subcarriers, m.num_rx, m.num_tx);
    }
    // As model::check_same_room: where both record their room, it is one (positions share a frame).
    if (io::other_scenario(m.scenario, m0.scenario) || io::other_area(m.area_min_m, m.area_max_m, m0.area_min_m, m0.area_max_m)) {
      raise("'{}' (room '{}', area [{}] to [{}] m) and '{}' (room '{}', area [{}] to [{}] m) were trained in different rooms: "
            "their positions are in different frames",
            files[0], m0.scenario, fmt::join(m0.area_min_m, ", "), fmt::join(m0.area_max_m, ", "), files[k], m.scenario,
            fmt::join(m.area_min_m, ", "), fmt::join(m.area_max_m, ", "));
    }
  }
  io::dataset_header h;
  // The grid the networks were trained on: its W and spacing give the bandwidth (VHT or HE).
  const double bandwidth = m0.num_subcarriers * m0.subcarrier_spacing_hz;
  const double carrier = m0.carrier_hz > 0 ? m0.carrier_hz : 5.21e9;
  h.numerology = numerology_at_spacing(bandwidth, m0.subcarrier_spacing_hz, carrier);
  h.numerology.used_subcarriers = m0.used_subcarriers;
  h.num_dims = m0.grid.num_dims;
  h.aps = {io::ap_info{.name = *m0.spec.input.ap, .num_rx = m0.num_rx, .num_tx = m0.num_tx, .position_m = {}}};
  return h;
}

// Each network's TX antenna in the reports (nullopt: a network of every TX antenna).
std::vector<std::optional<int>> tx_of(const std::vector<model::inference_model>& models, const std::vector<std::string>& files) {
  std::vector<std::optional<int>> tx;
  for (std::size_t k = 0; k < models.size(); ++k) {
    const auto t = models[k].spec.input.tx;
    if (const auto at = std::find(tx.begin(), tx.end(), t); at != tx.end()) {
      const auto j = static_cast<std::size_t>(at - tx.begin());
      const auto which = t ? fmt::format("TX {}", *t) : std::string("every TX antenna");  // as train --tx counts
      raise("'{}' and '{}' are both networks of {} (each report carries one estimate per TX antenna){}",
            j < files.size() ? files[j] : "?", k < files.size() ? files[k] : "?", which,
            j < files.size() && k < files.size() && files[j] == files[k] ? ": one --model given twice" : "");
    }
    tx.push_back(t);
  }
  // What a report can carry (live/report_message.h): 8 estimates, TX antennas 0..7.
  if (tx.size() > 8) raise("{} networks; a report carries at most 8", tx.size());
  for (const auto& t : tx) {
    if (t && (*t < 0 || *t > 7)) raise("a network of TX antenna {}; reports carry TX antennas 0..7", *t);
  }
  return tx;
}

std::vector<model::inference_model> checked_for_maps(std::vector<model::inference_model> models, bool maps,
                                                     const std::vector<std::string>& files) {
  if (maps) {
    for (std::size_t b = 0; b < models.size(); ++b) {
      if (models[b].spec.network.output != nn::output_kind::probmap || models[b].grid.points != models[0].grid.points) {
        raise("--maps: '{}' is not a probability-map network on the first one's grid", files[b]);
      }
    }
  }
  return models;
}

// The networks' one grid, by its id. One AP's networks on several grids are refused: each report
// carries one grid id, by which the service keeps the conflations to moments of one grid (as
// csipos fuse does); an id standing for several would pass any check.
std::uint64_t shared_grid_id(const std::vector<model::inference_model>& models, const std::vector<std::string>& files) {
  for (std::size_t k = 1; k < models.size(); ++k) {
    const auto& m = models[k];
    if (m.grid.num_dims != models.front().grid.num_dims || m.grid.points != models.front().grid.points) {
      raise("'{}' and '{}' map onto different grids ({} and {} points); one AP's networks share one grid (train them with one --grid)",
            files.empty() ? "?" : files.front(), k < files.size() ? files[k] : "?", models.front().grid.size(), m.grid.size());
    }
  }
  return grid::grid_fingerprint(models.front().grid);
}

model::locator_config locator_config_of(const agent_config& c) {
  model::locator_config lc;
  lc.method = fusion::method::averaging;  // the agent never fuses (estimate() only): no fusion precondition
  lc.precision = c.precision;
  lc.threads = c.threads;
  return lc;
}

std::string device_name(const std::array<std::uint8_t, 6>& mac) {
  return fmt::format("{:02x}{:02x}{:02x}{:02x}{:02x}{:02x}", mac[0], mac[1], mac[2], mac[3], mac[4], mac[5]);
}

std::set<std::array<std::uint8_t, 6>> macs_of(const std::vector<std::string>& devices) {
  std::set<std::array<std::uint8_t, 6>> out;
  for (const auto& d : devices) out.insert(capture::mac_from_string(d));
  return out;
}

}  // namespace

std::string to_string(frame_format f) {
  switch (f) {
    case frame_format::nexmon: return "nexmon";
    case frame_format::feitcsi: return "feitcsi";
    case frame_format::picoscenes: return "picoscenes";
  }
  return "unknown";
}

frame_format frame_format_from_string(const std::string& name) {
  if (name == "nexmon") return frame_format::nexmon;
  if (name == "feitcsi") return frame_format::feitcsi;
  if (name == "picoscenes") return frame_format::picoscenes;
  raise("unknown frame format '{}'; must be nexmon, feitcsi or picoscenes", name);
}

void validate(const agent_config& c) {
  if (!valid_name(c.site)) raise("agent_config::site = '{}'; must be 1..64 printable characters without '/', '+', '#' or spaces", c.site);
  if (!valid_name(c.ap)) raise("agent_config::ap = '{}'; must be 1..64 printable characters without '/', '+', '#' or spaces", c.ap);
  for (const auto& d : c.devices) {
    try {
      capture::mac_from_string(d);
    } catch (const error& e) {
      raise("agent_config::devices: '{}': {}", d, e.what());
    }
  }
  if (c.q_before_i && c.chip != capture::nexmon_chip::bcm4339 && c.chip != capture::nexmon_chip::bcm43455c0) {
    raise("agent_config::q_before_i is the int16 order of 4339 and 43455c0 firmware; chip {} stores no int16 pairs",
          capture::to_string(c.chip));
  }
  field_validator v("agent_config");
  visit_fields(v, c);
}

agent::agent(agent_config config, std::vector<model::inference_model> models, const std::vector<std::string>& files,
             std::uint64_t model_id, report_publisher& out)
    : config_((validate(config), std::move(config))),
      header_(one_ap_header(models, files)),
      carrier_recorded_(models.front().carrier_hz > 0),
      tx_(tx_of(models, files)),
      devices_(macs_of(config_.devices)),
      model_id_(model_id),
      grid_id_(shared_grid_id(models, files)),
      calibrated_(std::all_of(models.begin(), models.end(), [](const model::inference_model& m) { return m.calibration.fitted(); })),
      out_(out),
      locator_(checked_for_maps(std::move(models), config_.maps, files), header_, locator_config_of(config_)) {
  if (config_.format == frame_format::nexmon) {
    grouper_.emplace(header_.numerology, header_.aps[0].num_rx, header_.aps[0].num_tx,
                     capture::nexmon_options{.chip = config_.chip, .q_before_i = config_.q_before_i});
  } else {
    records_.emplace(config_.format == frame_format::feitcsi ? capture::record_format::feitcsi : capture::record_format::picoscenes,
                     header_.numerology, header_.aps[0].num_rx, header_.aps[0].num_tx, carrier_recorded_);
  }
}

void agent::take(std::span<const std::uint8_t> payload, double capture_time_s, double now_s) {
  auto row = records_ ? records_->decode(payload, capture_time_s) : grouper_->add(payload, capture_time_s);
  if (!row) return;
  if (!devices_.empty() && !devices_.contains(row->source_mac)) {
    ++counters_.other_devices;
    return;
  }
  ready_.push_back(std::move(*row));
  completed_at_.push_back(now_s);
}

void agent::expire(double capture_time_s) {
  if (grouper_) grouper_->expire(capture_time_s, config_.max_frame_age_s);
}

// The packets in ready_ as one batch through the networks: when packets come faster than one at
// a time can be computed, the ones waiting share a pass (the weights are read once per batch, the
// cost of a batch-1 pass), so the agent keeps up instead of falling behind; at low rates every
// batch is one packet.
void agent::report_ready(const std::function<double()>& now_s) {
  const std::size_t n = ready_.size();
  if (n == 0) return;
  const auto d = static_cast<std::size_t>(header_.num_dims), b_count = tx_.size();
  const std::size_t row_size = static_cast<std::size_t>(header_.numerology.num_subcarriers * header_.aps[0].num_rx * header_.aps[0].num_tx);
  // Made once for a full batch; a smaller one only shrinks the vectors (no allocation).
  if (chunk_.csi.empty()) chunk_ = io::make_chunk(header_, static_cast<std::size_t>(std::max<std::size_t>(n, static_cast<std::size_t>(config_.max_batch))));
  chunk_.num_samples = n;
  chunk_.positions.resize(n * d);
  chunk_.csi[0].resize(n * row_size);
  for (std::size_t i = 0; i < n; ++i) std::copy(ready_[i].csi.begin(), ready_[i].csi.end(), chunk_.csi[0].begin() + static_cast<std::ptrdiff_t>(i * row_size));
  const auto done = [&] {
    ready_.clear();
    completed_at_.clear();
  };
  try {
    locator_.estimate(chunk_, estimates_, config_.maps);
  } catch (const error& e) {  // e.g. maps asked of networks without one grid: every packet fails alike
    counters_.failures[e.what()] += n;
    return done();
  }
  ++counters_.batches;
  const auto& est = estimates_;
  const std::size_t k = config_.maps ? est.maps.size() / (n * b_count) : 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!est.usable[i]) {
      ++counters_.unusable;
      continue;
    }
    if (out_.in_flight() >= static_cast<std::size_t>(config_.max_queued)) {  // the broker is away (or slow): bounded
      ++counters_.queue_full;
      continue;
    }
    device_report r{.site = config_.site, .ap = config_.ap, .device = device_name(ready_[i].source_mac), .time_s = ready_[i].time_s,
                    .sequence = ready_[i].sequence, .model_id = model_id_, .grid_id = grid_id_, .dims = static_cast<int>(d),
                    .calibrated = calibrated_, .tx = {}};
    for (std::size_t b = 0; b < b_count; ++b) {
      const auto m = est.means.begin() + static_cast<std::ptrdiff_t>((i * b_count + b) * d);
      const auto v = est.covariances.begin() + static_cast<std::ptrdiff_t>((i * b_count + b) * d * d);
      tx_estimate t{.tx = tx_[b], .mean = {m, m + static_cast<std::ptrdiff_t>(d)}, .covariance = {v, v + static_cast<std::ptrdiff_t>(d * d)}, .map = {}};
      if (k > 0) {
        const auto p = est.maps.begin() + static_cast<std::ptrdiff_t>((i * b_count + b) * k);
        t.map.assign(p, p + static_cast<std::ptrdiff_t>(k));
      }
      r.tx.push_back(std::move(t));
    }
    try {  // a report that cannot be sent (a non-finite moment) is counted, not fatal
      out_.publish(report_topic(config_.site, config_.ap, r.device), encode_report(r));
      ++counters_.published;
      if (counters_.latency_s.size() < (1u << 22)) counters_.latency_s.push_back(now_s() - completed_at_[i]);
    } catch (const error& e) {
      // By reason (the message names the device: without a cap, every failing device a key).
      auto& f = counters_.failures;
      ++f[f.size() < 16 || f.contains(e.what()) ? std::string(e.what()) : std::string("other reasons")];
    }
  }
  done();
}

std::uint64_t models_id(const std::vector<model::inference_model>& models) {
  std::uint64_t h = fnv1a_offset;
  for (const auto& m : models) {
    h = fnv1a(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(&m.content_checksum), sizeof m.content_checksum), h);
  }
  return h;
}

std::string summary(const agent& a) {
  const auto& g = a.frames();
  const auto& c = a.counters();
  std::string dropped, notes;
  for (const auto& [why, n] : g.dropped) dropped += fmt::format("{}{} {}", dropped.empty() ? " (dropped: " : ", ", n, why);
  if (!dropped.empty()) dropped += ")";
  for (const auto& [why, n] : c.failures) notes += fmt::format("; {} packets not reported: {}", n, why);
  const auto q = [&](double p) { return c.latency_s.empty() ? 0.0 : eval::quantile(c.latency_s, p); };
  return fmt::format("{} frames, {} packets{}; {} reports published, {} packets unusable (zero CSI), {} of other devices; "
                     "{} batches; packet to report p50 {:.0f} us, p99 {:.0f} us{}",
                     g.packets_read, g.rows_kept, dropped, c.published, c.unusable, c.other_devices, c.batches, 1e6 * q(0.5),
                     1e6 * q(0.99), notes);
}

}  // namespace csipos::live
