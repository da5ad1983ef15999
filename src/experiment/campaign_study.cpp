// SPDX-License-Identifier: MIT
#include "csipos/experiment/campaign_study.h"

#include <cmath>

namespace csipos::experiment {

std::optional<campaign_study> campaign_study_of(const std::string& scenario) {
  if (scenario != "livingroom-multipoint") return std::nullopt;
  // bench/error_per_second.py --only mp-campaign --max-rows 128000, then --max-rows 256000 (it
  // resumes; the walks are prefixes of one another), 2026-12-21: 2 threads, bf16
  // products, prefixes of one walk, 4,000 test rows; the seconds are the paper's features'.
  return campaign_study{.scenario = scenario,
                        .hidden = {512, 256, 256, 128, 128},
                        .epochs = 15,
                        .batch_size = 128,
                        .learning_rate = 1e-3,
                        .precision = nn::training_precision::bf16,
                        .packet_rate_hz = 10.0,
                        .where = "docs/accuracy.md, \"Campaign length\"",
                        .points = {{32000, 72.0, 30.41, 7.56}, {64000, 132.0, 22.57, 4.51}, {128000, 253.0, 15.96, 3.02},
                                   {256000, 563.0, 8.85, std::nullopt}}};
}

std::optional<double> rows_for(const campaign_study& study, double target_cm) {
  if (study.points.size() < 2) return std::nullopt;
  const auto& a = study.points[study.points.size() - 2];
  const auto& b = study.points.back();
  const double ea = a.paper_method_cm, eb = b.paper_method_cm;
  if (!(ea > eb && eb > 0)) return std::nullopt;
  // e(n) = eb (n / nb)^-alpha through both points.
  const double alpha = std::log(ea / eb) / std::log(static_cast<double>(b.rows) / static_cast<double>(a.rows));
  return static_cast<double>(b.rows) * std::pow(eb / target_cm, 1.0 / alpha);
}

}  // namespace csipos::experiment
