// SPDX-License-Identifier: MIT
// The checkpoint file (io/checkpoint_file.h, docs/training.md): the model's JSON metadata (spec,
// grid, training-data signature, training report), its Torch-free inference form, and the
// network as LibTorch saved it. These run LibTorch; the deployed path reads the same file
// without it (model/inference_model.h).
#pragma once

#include "csipos/model/inference_model.h"
#include "csipos/model/model.h"

#include <filesystem>

namespace csipos::model {

/// Writes `m` to `path` atomically (a temporary file, then a rename).
void save_model(const trained_model& m, const std::filesystem::path& path);
/// Reads a file written by save_model, or a checkpoint of an earlier csipos (a bare LibTorch
/// archive; a one-line note on stderr says how to add its inference form); throws
/// csipos::error naming `path` when it is not a csipos checkpoint, is damaged, or its metadata
/// is incomplete.
trained_model load_model(const std::filesystem::path& path);

/// The deployed form of `m`: its card and its folded layers.
inference_model to_inference(const trained_model& m);

}  // namespace csipos::model
