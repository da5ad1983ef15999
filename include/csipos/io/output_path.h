// SPDX-License-Identifier: MIT
// The output policy every command follows before it does any work: an output goes into an
// existing, writable directory, is not an existing directory where a file is meant, and is none
// of the command's inputs (the same file under any name, std::filesystem::equivalent), and
// replaces only a file of its own kind. The writers then create a temporary file and rename it
// into place.
#pragma once

#include <filesystem>
#include <span>

namespace csipos::io {

/// What an output is. An existing file is replaced only by an output of its own kind: a typo
/// that names the training set as --positions-out, or a dataset as predict's --out, would
/// otherwise destroy it.
enum class output_kind {
  dataset, predictions, model, features, fusion_weights,
  /// fusion-service --positions-out: JSON lines of position messages ({"v", "site", "position", ...}).
  position_lines,
  /// evaluate --json: one object {"n", "mean_m", "pred", ...}.
  evaluation_json,
  /// fuse --save-calibration: {"format": "csipos-fusion-calibration", ...} (pipeline/fusion_calibration_file.h).
  fusion_calibration,
};

/// Throws csipos::error "'<output>' is also an input ..." / "... directory '<dir>' does not exist"
/// / "... is not writable" / "... is a directory" when `output` cannot be written as a new file,
/// and "'<output>' exists and is a csipos dataset, not ..." when it is a file of another kind
/// than `kind` (for the HDF5 kinds, its "format" attribute; for the JSON kinds, its keys). An
/// empty file may be replaced by any.
void check_output_path(const std::filesystem::path& output, std::span<const std::filesystem::path> inputs, output_kind kind);


}  // namespace csipos::io
