// SPDX-License-Identifier: MIT
// A coverage_summary as `csipos evaluate --json` and the experiment's results.json write it:
// {nominal, covered, mean_log_likelihood (null when -inf: JSON has no infinities), median_area_95}.
// Header-only, for the callers that already use nlohmann::json.
#pragma once

#include "csipos/eval/coverage.h"

#include <nlohmann/json.hpp>

#include <cmath>

namespace csipos::eval {

inline nlohmann::ordered_json coverage_json(const coverage_summary& c) {
  return {{"nominal", nominal_coverages},
          {"covered", c.covered},
          {"mean_log_likelihood",
           std::isfinite(c.mean_log_likelihood) ? nlohmann::ordered_json(c.mean_log_likelihood) : nlohmann::ordered_json()},
          {"median_area_95", c.median_area_95}};
}

}  // namespace csipos::eval
