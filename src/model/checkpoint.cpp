// SPDX-License-Identifier: MIT
#include "csipos/model/checkpoint.h"

#include "checkpoint_metadata_impl.h"
#include "csipos/core/error.h"
#include "csipos/io/checkpoint_file.h"
#include "csipos/nn/dense_network.h"

#include <fmt/format.h>

#include <cstdio>
#include <mutex>
#include <set>

namespace csipos::model {

void save_model(const trained_model& m, const std::filesystem::path& path) {
  io::checkpoint_file c;
  c.metadata = metadata_text(m);
  for (auto& l : m.model.folded_layers()) {
    c.layers.push_back({.in = l.in, .out = l.out, .weight = std::move(l.weight), .bias = std::move(l.bias), .relu = l.relu});
  }
  c.torch_archive = m.model.archive_bytes({});
  io::write_checkpoint_file(path, c);
}

trained_model load_model(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) raise("cannot read '{}': no such file", path.string());
  if (io::is_torch_archive(path)) {
    // A checkpoint of an earlier csipos: the LibTorch archive alone, its metadata inside. It
    // loads as before; only the deployed path, which reads the inference form, cannot use it.
    std::string text;
    auto network = nn::positioning_model::load(path, text);
    static std::mutex noted_mutex;
    static std::set<std::string> noted;
    {
      const std::lock_guard lock(noted_mutex);
      if (noted.insert(path.string()).second) {
        std::fprintf(stderr, "note: '%s' is a checkpoint of an earlier csipos, read through LibTorch; "
                     "`csipos upgrade-model --in %s --out NEW.ckpt` adds its Torch-free inference form\n",
                     path.c_str(), path.c_str());
      }
    }
    const auto num_outputs = network.num_outputs();
    return trained_model{card_from_metadata(text, path, num_outputs), std::move(network), {}};
  }
  const auto c = io::read_checkpoint_file(path, true);
  std::string archive_metadata;  // empty: the file's own /metadata is the model's
  auto network = nn::positioning_model::from_archive(c.torch_archive, path.string(), archive_metadata);
  const auto num_outputs = network.num_outputs();
  trained_model m{card_from_metadata(c.metadata, path, num_outputs), std::move(network), {}};
  if (c.layers.empty() || c.layers.front().in != m.model.num_features() || c.layers.back().out != num_outputs) {
    raise("cannot read '{}': its inference form does not fit its network ({} features, {} outputs)", path.string(),
          m.model.num_features(), num_outputs);
  }
  return m;
}

inference_model to_inference(const trained_model& m) {
  return inference_model{static_cast<const model_card&>(m), m.model.folded_layers(), 0};
}

}  // namespace csipos::model
