// SPDX-License-Identifier: MIT
// A fusion rule's calibration on disk (fusion/rule_calibration.h): what `csipos fuse
// --save-calibration` writes and `csipos fusion-service --calibration` reads. JSON:
//   {"format": "csipos-fusion-calibration", "version": 1,
//    "rule": "gauss-full", "temperature": 1, "inputs_calibrated": true,
//    "receivers": [{"ap": "AP1", "tx": "0"}, {"ap": "AP2", "tx": "all"}, ...],
//    "source": "train.h5", "source_fingerprint": "...",
//    "calibration": {"variance_scale", "level_scales", "num_rows", "raw_covered",
//                    "gaussian_covered", "calibrated_covered"}}
// the calibration section being a checkpoint's (eval/variance_calibration.h field list).
#pragma once

#include "csipos/fusion/rule_calibration.h"

#include <filesystem>
#include <string>

namespace csipos::pipeline {

struct fusion_calibration_file {
  fusion::rule_calibration calibration;
  /// The dataset whose held-back rows it was fitted on, and its io::dataset_fingerprint.
  std::string source, source_fingerprint;
};

/// Writes atomically (io/text_file.h); throws csipos::error when the calibration is not fitted.
void write_fusion_calibration_file(const std::filesystem::path& path, const fusion_calibration_file& f);
/// Reads and validates; throws csipos::error "cannot read '<path>': ..." naming the field.
fusion_calibration_file read_fusion_calibration_file(const std::filesystem::path& path);

}  // namespace csipos::pipeline
