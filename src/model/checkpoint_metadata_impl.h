// SPDX-License-Identifier: MIT
// A checkpoint's JSON metadata (docs/training.md): a model_card written through its field
// lists, and read back with every version's upgrades and checks. Torch-free: both the LibTorch
// checkpoint path and the deployed path read it.
#pragma once

#include "csipos/model/model.h"

#include <filesystem>
#include <string>

namespace csipos::model {

std::string metadata_text(const model_card& m);
/// The card `text` describes, checked; errors name `path`. `num_outputs` is the network's
/// output count, which a probability map's grid must match.
model_card card_from_metadata(const std::string& text, const std::filesystem::path& path, std::size_t num_outputs);

}  // namespace csipos::model
