// SPDX-License-Identifier: MIT
// A trained network in its deployed form, without LibTorch: the model's card (what it reads,
// its grid, the data it was trained on) and its six layers with BatchNorm folded
// (nn/dense_network.h). A checkpoint stores it beside the LibTorch archive
// (io/checkpoint_file.h), so the agent and the locator read it with no LibTorch loaded.
#pragma once

#include "csipos/model/model.h"
#include "csipos/nn/dense_network.h"

#include <filesystem>
#include <vector>

namespace csipos::model {

struct inference_model : model_card {
  /// The folded layers in float: y = W x + b, ReLU after all but the last.
  std::vector<nn::dense_layer> layers;
  /// The checkpoint's content checksum (io/checkpoint_file.h; 0 when not read from a file).
  std::uint64_t content_checksum = 0;

  std::size_t num_features() const { return layers.empty() ? 0 : layers.front().in; }
  std::size_t num_outputs() const { return layers.empty() ? 0 : layers.back().out; }
  /// The network to run, its weights in `precision`.
  nn::dense_network network(nn::weight_precision precision) const;
};

/// Reads a checkpoint's inference form and card, without LibTorch; throws csipos::error naming
/// `path` when it is not a csipos checkpoint, is damaged, or was written by an earlier csipos
/// (a bare LibTorch archive: the message says how to convert it).
inference_model load_inference_model(const std::filesystem::path& path);

}  // namespace csipos::model
