// SPDX-License-Identifier: MIT
// A fusion rule's covariance calibration (docs/fusion.md, "Calibrated covariances"): fitted by
// `csipos fuse --save-calibration` on the networks' held-back rows fused with the rule, read by
// the fusion service, which scales each fix's covariance by it and states the calibrated
// ellipses in its position message. Saved as pipeline/fusion_calibration_file.h.
#pragma once

#include "csipos/core/receiver_id.h"
#include "csipos/eval/variance_calibration.h"
#include "csipos/fusion/method.h"

#include <span>
#include <vector>

namespace csipos::fusion {

struct rule_calibration {
  /// The rule it was fitted for, and probability conflation's temperature.
  method rule = method::gaussian_conflation;
  double temperature = 1.0;
  /// The networks fused, in the fit's order. A fix of other receivers (an AP missing from a
  /// packet, another AP's network) is not what it was fitted on.
  std::vector<receiver_id> receivers;
  /// Whether the networks stated their calibrated covariances when fused (predict's default):
  /// the fused covariance it scales is then of calibrated inputs, as the agents' reports say.
  bool inputs_calibrated = true;
  eval::variance_calibration calibration;
};

/// Whether a fix fused from exactly `receivers` (any order) is what `c` was fitted on.
bool fits_receivers(const rule_calibration& c, std::span<const receiver_id> receivers);

}  // namespace csipos::fusion
