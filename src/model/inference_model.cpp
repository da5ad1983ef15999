// SPDX-License-Identifier: MIT
#include "csipos/model/inference_model.h"

#include "checkpoint_metadata_impl.h"
#include "csipos/core/error.h"
#include "csipos/io/checkpoint_file.h"

namespace csipos::model {

nn::dense_network inference_model::network(nn::weight_precision precision) const {
  return nn::dense_network(layers, spec.network.output, precision);
}

inference_model load_inference_model(const std::filesystem::path& path) {
  auto c = io::read_checkpoint_file(path, false);
  const std::size_t outputs = c.layers.back().out;
  inference_model m{card_from_metadata(c.metadata, path, outputs), {}, c.checksum};
  for (auto& l : c.layers) {
    m.layers.push_back({.in = l.in, .out = l.out, .weight = std::move(l.weight), .bias = std::move(l.bias), .relu = l.relu});
  }
  // The network's shape as its spec says: five hidden widths, then K map points or D coordinates.
  const auto& hidden = m.spec.network.hidden;
  bool fits = m.layers.size() == hidden.size() + 1;
  for (std::size_t i = 0; fits && i < hidden.size(); ++i) fits = m.layers[i].out == static_cast<std::size_t>(hidden[i]) && m.layers[i].relu;
  fits = fits && !m.layers.back().relu;
  if (!fits) raise("cannot read '{}': its inference layers do not have the widths its metadata gives", path.string());
  return m;
}

}  // namespace csipos::model
