// SPDX-License-Identifier: MIT
// Provenance checks of the CLI (docs/safety.md): prediction files record the content fingerprint
// of the dataset their rows come from; combining files of different datasets is refused unless
// the user says --allow-mismatch. Files written before fingerprints existed carry none and are
// not checked.
#pragma once

#include "csipos/io/dataset.h"
#include "csipos/io/prediction_file.h"

#include <string>
#include <vector>

namespace csipos::app {

/// Refuses predictions `p` (read from `pred_path`) made on another dataset than `data`, unless
/// `allow_mismatch`; csipos::error naming both files.
void check_same_source(const io::prediction_file& p, const std::string& pred_path, const io::dataset_reader& data,
                       bool allow_mismatch);

/// Refuses `files` (read from `paths`) that do not all come from one dataset.
void check_one_source(const std::vector<io::prediction_file>& files, const std::vector<std::string>& paths);

}  // namespace csipos::app
