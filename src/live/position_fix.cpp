// SPDX-License-Identifier: MIT
#include "csipos/live/position_fix.h"

#include "csipos/core/error.h"
#include "csipos/fusion/averaging.h"
#include "csipos/fusion/fuse_sample.h"
#include "csipos/fusion/gaussian_conflation.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <optional>

namespace csipos::live {

bool fuses_from_moments(fusion::method m) {
  return m == fusion::method::averaging || m == fusion::method::gaussian_conflation ||
         m == fusion::method::gaussian_conflation_full;
}

bool fuses_from_maps(fusion::method m) { return m == fusion::method::probability_conflation || m == fusion::method::nn_fusion; }

namespace {

// The slot of (AP, TX) in the layer, or nullopt.
std::optional<std::size_t> slot_of(const nn_layer& nn, const std::string& ap, int tx) {
  for (std::size_t b = 0; b < nn.slots.size(); ++b) {
    if (nn.slots[b].ap == ap && nn.slots[b].tx == tx) return b;
  }
  return std::nullopt;
}

}  // namespace

position_fix fuse_set(const aligned_set& set, fusion::method m, double variance_floor_m2, map_rule_inputs in) {
  if (!fuses_from_moments(m) && !fuses_from_maps(m)) raise("the fusion service runs avg, gauss, gauss-full, prob or nn, not {}", fusion::paper_label(m));
  const bool nn = m == fusion::method::nn_fusion;
  if (m == fusion::method::probability_conflation && in.grid == nullptr) raise("fuse_set: {} needs the maps' grid", fusion::paper_label(m));
  if (nn && in.nn == nullptr) raise("fuse_set: NN fusion needs its trained layer");
  if (set.reports.empty()) raise("fuse_set: a set without reports");
  position_fix fix;
  fix.device = set.device;
  fix.site = set.reports.front().site;
  fix.sequence = set.sequence;
  fix.time_s = set.time_s;
  fix.dims = set.reports.front().dims;
  fix.missing_aps = set.missing_aps;
  fix.rule = m;
  const auto d = static_cast<std::size_t>(fix.dims);
  const std::size_t k = nn ? in.nn->layer.num_grid_points() : in.grid != nullptr ? in.grid->size() : 0;
  const int layer_dims = nn ? in.nn->layer.num_dims() : in.grid != nullptr ? in.grid->num_dims : fix.dims;
  if (fuses_from_maps(m) && layer_dims != fix.dims) {
    raise("the service's {} is {}-D, the reports {}-D", nn ? "NN fusion layer" : "grid", layer_dims, fix.dims);
  }
  if (nn && (in.nn->residual_covariance.size() != d * d || in.nn->slots.size() != in.nn->layer.num_maps())) {
    raise("fuse_set: the NN fusion layer has {} slots for {} maps and a {}-value residual covariance", in.nn->slots.size(),
          in.nn->layer.num_maps(), in.nn->residual_covariance.size());
  }
  std::vector<double> means, variances, covariances;
  std::vector<float> maps;
  std::vector<bool> filled(nn ? in.nn->slots.size() : 0, false);
  if (nn) maps.assign(in.nn->slots.size() * k, 0.0f);
  const bool with_maps = fuses_from_maps(m);
  for (const auto& r : set.reports) {
    if (r.dims != fix.dims) raise("device '{}': AP '{}' reports {}-D, another {}-D", set.device, r.ap, r.dims, fix.dims);
    const int maps_before = fix.num_maps;
    for (const auto& t : r.tx) {
      std::size_t slot = 0;
      if (nn) {
        const auto found = slot_of(*in.nn, r.ap, t.tx);
        if (!found) {
          ++fix.num_unused_maps;
          continue;
        }
        slot = *found;
      }
      if (with_maps) {
        if (t.map.size() != k) {
          raise("{} needs maps of {} points; AP '{}' sent {} (the agents must send their maps, on the service's grid)",
                fusion::paper_label(m), k, r.ap, t.map.size());
        }
        if (nn) {
          if (filled[slot]) raise("AP '{}' sent TX {} twice", r.ap, t.tx);
          filled[slot] = true;
          std::copy(t.map.begin(), t.map.end(), maps.begin() + static_cast<std::ptrdiff_t>(slot * k));
        } else {
          maps.insert(maps.end(), t.map.begin(), t.map.end());
        }
      }
      means.insert(means.end(), t.mean.begin(), t.mean.end());
      covariances.insert(covariances.end(), t.covariance.begin(), t.covariance.end());
      for (std::size_t j = 0; j < d; ++j) variances.push_back(t.covariance[j * d + j]);
      ++fix.num_maps;
    }
    if (fix.num_maps > maps_before) fix.aps.push_back(r.ap);  // NN fusion: an AP whose maps all lacked a slot did not go in
  }
  std::sort(fix.aps.begin(), fix.aps.end());
  if (nn && fix.num_maps == 0) {
    std::string got, want;
    for (const auto& r : set.reports) {
      for (const auto& t : r.tx) got += fmt::format("{}{} TX {}", got.empty() ? "" : ", ", r.ap, t.tx);
    }
    for (const auto& s : in.nn->slots) want += fmt::format("{}{} TX {}", want.empty() ? "" : ", ", s.ap, s.tx);
    raise("device '{}': the reports' maps ({}) are none of the NN fusion layer's ({})", set.device, got, want);
  }
  // The layer weighs all B' maps; without one of them it would weigh a zero map. Averaging of
  // the maps there are is where its training started.
  if (nn && std::find(filled.begin(), filled.end(), false) != filled.end()) fix.rule = fusion::method::averaging;
  const std::size_t b = static_cast<std::size_t>(fix.num_maps);
  std::span<double> x(fix.fused.data(), d), cov(fix.covariance.data(), d * d);
  std::array<double, 3> var{};
  switch (fix.rule) {
    case fusion::method::averaging:
      // As fuse_sample: the mean of the means, sum var / B'^2 per axis (independent errors).
      fusion::average_means(means, fix.dims, x);
      for (std::size_t j = 0; j < d; ++j) {
        for (std::size_t l = 0; l < b; ++l) var[j] += variances[l * d + j];
        var[j] /= static_cast<double>(b * b);
      }
      break;
    case fusion::method::gaussian_conflation:
      fusion::gaussian_conflation(means, variances, fix.dims, x, std::span<double>(var.data(), d), variance_floor_m2);
      break;
    case fusion::method::probability_conflation: {
      // The paper's rule on the maps themselves, exactly as csipos fuse runs it.
      fusion::fuse_options o;
      o.method = m;
      o.variance_floor_m2 = variance_floor_m2;
      std::vector<float> fused(in.grid->size());
      fusion::fuse_sample(o, *in.grid, means, variances, maps, nullptr, x, std::span<double>(var.data(), d), fused);
      break;
    }
    case fusion::method::nn_fusion:
      in.nn->layer.apply(maps, x);
      std::copy(in.nn->residual_covariance.begin(), in.nn->residual_covariance.end(), cov.begin());
      break;
    case fusion::method::gaussian_conflation_full:
      fusion::gaussian_conflation_full(means, covariances, fix.dims, x, cov, variance_floor_m2);
      break;
  }
  if (fix.rule != fusion::method::gaussian_conflation_full && fix.rule != fusion::method::nn_fusion) {
    std::fill(cov.begin(), cov.end(), 0.0);
    for (std::size_t j = 0; j < d; ++j) cov[j * d + j] = var[j];
  }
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
  return j.dump();
}

std::string position_topic(std::string_view site, std::string_view device) {
  if (!valid_name(site) || !valid_name(device)) raise("position topic: invalid site '{}' or device '{}'", site, device);
  return fmt::format("csipos/v1/{}/positions/{}", site, device);
}

}  // namespace csipos::live
