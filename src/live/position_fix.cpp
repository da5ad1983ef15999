// SPDX-License-Identifier: MIT
#include "csipos/live/position_fix.h"

#include "csipos/core/error.h"
#include "csipos/fusion/averaging.h"
#include "csipos/fusion/fuse_sample.h"
#include "csipos/fusion/gaussian_conflation.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>

namespace csipos::live {

bool fuses_from_moments(fusion::method m) {
  return m == fusion::method::averaging || m == fusion::method::gaussian_conflation ||
         m == fusion::method::gaussian_conflation_full;
}

bool fuses_from_maps(fusion::method m) { return m == fusion::method::probability_conflation; }

position_fix fuse_set(const aligned_set& set, fusion::method m, double variance_floor_m2, const grid::grid* g) {
  if (!fuses_from_moments(m) && !fuses_from_maps(m)) {
    raise("the fusion service runs avg, gauss, gauss-full or prob; {} needs trained weights", fusion::paper_label(m));
  }
  if (fuses_from_maps(m) && g == nullptr) raise("fuse_set: {} needs the maps' grid", fusion::paper_label(m));
  if (set.reports.empty()) raise("fuse_set: a set without reports");
  position_fix fix;
  fix.device = set.device;
  fix.site = set.reports.front().site;
  fix.sequence = set.sequence;
  fix.time_s = set.time_s;
  fix.dims = set.reports.front().dims;
  fix.missing_aps = set.missing_aps;
  const auto d = static_cast<std::size_t>(fix.dims);
  std::vector<double> means, variances, covariances;
  std::vector<float> maps;
  const bool with_maps = fuses_from_maps(m);
  for (const auto& r : set.reports) {
    if (r.dims != fix.dims) raise("device '{}': AP '{}' reports {}-D, another {}-D", set.device, r.ap, r.dims, fix.dims);
    fix.aps.push_back(r.ap);
    for (const auto& t : r.tx) {
      if (with_maps) {
        if (t.map.size() != g->size()) {
          raise("{} needs maps of {} points; AP '{}' sent {} (csipos agent --maps, the service's --grid)", fusion::paper_label(m),
                g->size(), r.ap, t.map.size());
        }
        maps.insert(maps.end(), t.map.begin(), t.map.end());
      }
      means.insert(means.end(), t.mean.begin(), t.mean.end());
      covariances.insert(covariances.end(), t.covariance.begin(), t.covariance.end());
      for (std::size_t j = 0; j < d; ++j) variances.push_back(t.covariance[j * d + j]);
      ++fix.num_maps;
    }
  }
  std::sort(fix.aps.begin(), fix.aps.end());
  const std::size_t b = static_cast<std::size_t>(fix.num_maps);
  std::span<double> x(fix.fused.data(), d), cov(fix.covariance.data(), d * d);
  std::array<double, 3> var{};
  switch (m) {
    case fusion::method::averaging:
      // As fuse_sample: the mean of the means, sum var / B'^2 per axis (independent errors).
      fusion::average_means(means, fix.dims, x);
      for (std::size_t j = 0; j < d; ++j) {
        for (std::size_t k = 0; k < b; ++k) var[j] += variances[k * d + j];
        var[j] /= static_cast<double>(b * b);
      }
      break;
    case fusion::method::gaussian_conflation:
      fusion::gaussian_conflation(means, variances, fix.dims, x, std::span<double>(var.data(), d), variance_floor_m2);
      break;
    case fusion::method::probability_conflation: {
      // The paper's rule on the maps themselves, exactly as csipos fuse runs it.
      if (g->num_dims != fix.dims) raise("the service's grid is {}-D, the reports {}-D", g->num_dims, fix.dims);
      fusion::fuse_options o;
      o.method = m;
      o.variance_floor_m2 = variance_floor_m2;
      std::vector<float> fused(g->size());
      fusion::fuse_sample(o, *g, means, variances, maps, nullptr, x, std::span<double>(var.data(), d), fused);
      break;
    }
    default:
      fusion::gaussian_conflation_full(means, covariances, fix.dims, x, cov, variance_floor_m2);
      break;
  }
  if (m != fusion::method::gaussian_conflation_full) {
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
  return j.dump();
}

std::string position_topic(std::string_view site, std::string_view device) {
  if (!valid_name(site) || !valid_name(device)) raise("position topic: invalid site '{}' or device '{}'", site, device);
  return fmt::format("csipos/v1/{}/positions/{}", site, device);
}

}  // namespace csipos::live
