// SPDX-License-Identifier: MIT
#include "csipos/fusion/probability_conflation.h"

#include "csipos/core/check.h"
#include "csipos/core/error.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace csipos::fusion {

void validate(const conflation_config& c) {
  if (!(c.temperature > 0.0 && std::isfinite(c.temperature))) {
    raise("conflation_config::temperature = {}; must be > 0", c.temperature);
  }
  if (!(c.floor > 0.0 && c.floor <= 1e-3)) raise("conflation_config::floor = {}; must be in (0, 1e-3]", c.floor);
}

conflation_result conflate_maps(std::span<const float> maps_bk, std::size_t num_maps,
                                const conflation_config& config, std::span<float> fused_k) {
  const std::size_t k = fused_k.size();
  CSIPOS_CHECK(num_maps >= 1 && k >= 1 && maps_bk.size() == num_maps * k);
  const double log_floor = std::log(config.floor), inv_t = 1.0 / config.temperature;
  thread_local std::vector<double> log_p;
  log_p.assign(k, 0.0);
  bool any_overlap = false;
  for (std::size_t j = 0; j < k; ++j) {
    double s = 0.0;
    bool above = true;
    for (std::size_t b = 0; b < num_maps; ++b) {
      const double p = maps_bk[b * k + j];
      if (p > config.floor) {
        s += std::log(p);
      } else {
        s += log_floor;
        above = false;
      }
    }
    any_overlap = any_overlap || above;
    log_p[j] = s * inv_t;
  }
  // Normalise by log-sum-exp: the largest term is exp(0) = 1, so the sum is in [1, K].
  const double top = *std::max_element(log_p.begin(), log_p.end());
  double sum = 0.0;
  for (auto& v : log_p) sum += (v = std::exp(v - top));
  for (std::size_t j = 0; j < k; ++j) fused_k[j] = static_cast<float>(log_p[j] / sum);
  return {.floored = !any_overlap};
}

}  // namespace csipos::fusion
