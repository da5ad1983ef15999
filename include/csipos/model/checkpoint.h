// SPDX-License-Identifier: MIT
// The checkpoint file: one LibTorch archive with the weights and, as JSON metadata, the model's
// spec, grid, training-data signature and training report (docs/training.md).
#pragma once

#include "csipos/model/model.h"

#include <filesystem>

namespace csipos::model {

/// Writes `m` to `path` atomically (a temporary file, then a rename).
void save_model(const trained_model& m, const std::filesystem::path& path);
/// Reads a file written by save_model; throws csipos::error naming `path` when it is not a
/// csipos checkpoint, is damaged, or its metadata is incomplete.
trained_model load_model(const std::filesystem::path& path);

}  // namespace csipos::model
