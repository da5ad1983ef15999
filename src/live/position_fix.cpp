// SPDX-License-Identifier: MIT
#include "csipos/live/position_fix.h"

#include "csipos/core/error.h"
#include "csipos/eval/coverage.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <optional>

namespace csipos::live {

namespace {

// The slot of a receiver in NN fusion's layer, or nullopt.
std::optional<std::size_t> slot_of(std::span<const receiver_id> slots, const receiver_id& r) {
  const auto it = std::find(slots.begin(), slots.end(), r);
  return it == slots.end() ? std::nullopt : std::optional(static_cast<std::size_t>(it - slots.begin()));
}

}  // namespace

position_fix fuse_set(const aligned_set& set, fusion::method m, const fusion::fuse_context& context, std::span<const receiver_id> nn_slots) {
  const auto reads = fusion::reads(m);
  const bool nn = m == fusion::method::nn_fusion;
  if (reads.grid && context.grid == nullptr) raise("fuse_set: {} needs the maps' grid", fusion::paper_label(m));
  if (reads.weights && context.nn == nullptr) raise("fuse_set: {} needs its trained layer", fusion::paper_label(m));
  if (set.reports.empty()) raise("fuse_set: a set without reports");
  position_fix fix;
  fix.device = set.device;
  fix.site = set.reports.front().site;
  fix.sequence = set.sequence;
  fix.time_s = set.time_s;
  fix.dims = set.reports.front().dims;
  fix.missing_aps = set.missing_aps;
  fix.rule = m;
  fix.inputs_calibrated = std::all_of(set.reports.begin(), set.reports.end(), [](const device_report& r) { return r.calibrated; });
  const auto d = static_cast<std::size_t>(fix.dims);
  const std::size_t k = nn ? context.nn->num_grid_points() : context.grid != nullptr ? context.grid->size() : 0;
  const int layer_dims = nn ? context.nn->num_dims() : context.grid != nullptr ? context.grid->num_dims : fix.dims;
  if (reads.maps && layer_dims != fix.dims) {
    raise("the service's {} is {}-D, the reports {}-D", nn ? "NN fusion layer" : "grid", layer_dims, fix.dims);
  }
  if (nn && (context.nn_covariance.size() != d * d || nn_slots.size() != context.nn->num_maps())) {
    raise("fuse_set: the NN fusion layer has {} slots for {} maps and a {}-value residual covariance", nn_slots.size(),
          context.nn->num_maps(), context.nn_covariance.size());
  }
  // Moments of maps on different grids (another --grid, or another room's networks) are refused
  // by the rules that weigh them, as csipos fuse refuses them; averaging takes only the means,
  // and says so (fix.mixed_grids).
  const auto& first = set.reports.front();
  for (const auto& r : set.reports) {
    if (r.grid_id != 0 && first.grid_id != 0 && r.grid_id != first.grid_id) {
      fix.mixed_grids = true;
      if (m != fusion::method::averaging) {
        // Named in one order whichever report came first: the service counts packets by reason.
        const bool swap = r.ap < first.ap;
        const auto& a = swap ? r : first;
        const auto& b = swap ? first : r;
        raise("APs '{}' and '{}' run networks on different grids (grid ids {:016x} and {:016x}); {} needs one grid", a.ap, b.ap,
              a.grid_id, b.grid_id, fusion::paper_label(m));
      }
    }
  }
  // NN fusion: one estimate per slot, in the layer's order; else one per map, in report order.
  std::vector<fusion::estimate> estimates(nn ? nn_slots.size() : 0);
  std::vector<bool> filled(estimates.size(), false);
  for (const auto& r : set.reports) {
    if (r.dims != fix.dims) raise("device '{}': AP '{}' reports {}-D, another {}-D", set.device, r.ap, r.dims, fix.dims);
    const int maps_before = fix.num_maps;
    for (std::size_t j = 0; j < r.tx.size(); ++j) {
      const auto& t = r.tx[j];
      fusion::estimate* e = nullptr;
      if (nn) {
        const auto slot = slot_of(nn_slots, r.receiver(j));
        if (!slot) {
          ++fix.num_unused_maps;
          continue;
        }
        if (filled[*slot]) raise("device '{}': {} sent twice", set.device, label(r.receiver(j)));
        filled[*slot] = true;
        e = &estimates[*slot];
      } else {
        e = &estimates.emplace_back();
      }
      if (reads.maps) {
        if (t.map.size() != k) {
          raise("{} needs maps of {} points; AP '{}' sent {} (the agents must send their maps, on the service's grid)",
                fusion::paper_label(m), k, r.ap, t.map.size());
        }
        e->map = t.map;
      }
      std::copy_n(t.mean.begin(), d, e->mean.begin());
      std::copy_n(t.covariance.begin(), d * d, e->covariance.begin());
      e->full_covariance = true;
      ++fix.num_maps;
    }
    if (fix.num_maps > maps_before) fix.aps.push_back(r.ap);  // NN fusion: an AP whose maps all lacked a slot did not go in
  }
  std::sort(fix.aps.begin(), fix.aps.end());
  if (nn && fix.num_maps == 0) {
    std::string got, want;
    for (const auto& r : set.reports) {
      for (std::size_t j = 0; j < r.tx.size(); ++j) got += fmt::format("{}{}", got.empty() ? "" : "; ", label(r.receiver(j)));
    }
    for (const auto& s : nn_slots) want += fmt::format("{}{}", want.empty() ? "" : "; ", label(s));
    raise("device '{}': the reports' maps ({}) are none of the NN fusion layer's ({})", set.device, got, want);
  }
  // The layer weighs all B' maps; without one of them it would weigh a zero map. Averaging of
  // the maps there are is where its training started.
  if (nn && std::find(filled.begin(), filled.end(), false) != filled.end()) {
    fix.rule = fusion::method::averaging;
    std::vector<fusion::estimate> present;
    for (std::size_t b = 0; b < estimates.size(); ++b) {
      if (filled[b]) present.push_back(estimates[b]);
    }
    estimates = std::move(present);
  }
  auto c = context;
  c.num_dims = fix.dims;
  const auto fused = fusion::fuse(fix.rule, estimates, c);
  fix.fused = fused.position;
  std::copy_n(fused.covariance.begin(), d * d, fix.covariance.begin());
  fix.position = fix.fused;
  return fix;
}

std::string encode_position(const position_fix& f) {
  const auto d = static_cast<std::size_t>(f.dims);
  nlohmann::ordered_json j;
  j["v"] = 1;
  j["site"] = f.site;
  j["device"] = f.device;
  j["sequence"] = f.sequence;
  j["time_s"] = f.time_s;
  j["position"] = std::vector<double>(f.position.begin(), f.position.begin() + static_cast<std::ptrdiff_t>(d));
  j["covariance"] = std::vector<double>(f.covariance.begin(), f.covariance.begin() + static_cast<std::ptrdiff_t>(d * d));
  j["fused"] = std::vector<double>(f.fused.begin(), f.fused.begin() + static_cast<std::ptrdiff_t>(d));
  j["tracked"] = f.tracked;
  j["aps"] = f.aps;
  j["missing_aps"] = f.missing_aps;
  j["maps"] = f.num_maps;
  j["rule"] = fusion::to_string(f.rule);
  j["covariance_kind"] = to_string(f.covariance_kind);
  j["inputs_calibrated"] = f.inputs_calibrated;
  j["ellipse_levels"] = eval::nominal_coverages;
  j["ellipse_scales"] = f.ellipse_scales;
  return j.dump();
}

std::string to_string(fix_covariance kind) {
  switch (kind) {
    case fix_covariance::fused: return "fused";
    case fix_covariance::calibrated: return "calibrated";
    case fix_covariance::tracked: return "tracked";
  }
  return "?";
}

std::string position_topic(std::string_view site, std::string_view device) {
  if (!valid_name(site) || !valid_name(device)) raise("position topic: invalid site '{}' or device '{}'", site, device);
  return fmt::format("csipos/v1/{}/positions/{}", site, device);
}

}  // namespace csipos::live
