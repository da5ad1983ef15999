// SPDX-License-Identifier: MIT
#include "csipos/model/model.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "csipos/core/error.h"

#include <cmath>

namespace csipos::model {

io::prediction_file predict(const trained_model& m, const io::dataset_reader& reader, int threads, stated_covariance covariance) {
  check_compatible(m, reader);
  const auto data = pipeline::extract_features(reader, m.spec.input, threads);
  if (data.num_rows == 0) {
    raise("'{}' has no rows{}", reader.path().string(),
          reader.num_samples() == 0 ? std::string() : fmt::format(" with usable CSI ({} dropped)", data.num_dropped));
  }
  if (data.num_features != m.model.num_features()) {
    raise("model expects {} features per row, '{}' gives {}{}", m.model.num_features(), reader.path().string(),
          data.num_features, features::taps_hint(m.spec.input.features, reader.header().numerology));
  }
  io::prediction_file p;
  p.num_dims = reader.header().num_dims;
  p.num_rows = data.num_rows;
  p.num_dropped = data.num_dropped;
  p.source_rows = data.rows;
  p.source = reader.path().string();
  p.source_fingerprint = io::dataset_fingerprint(reader);
  // The receiver as this dataset names it (a model from before names held an index).
  p.receiver = pipeline::named_selection(m.spec.input, reader.header(), p.source).receiver();
  const auto d = static_cast<std::size_t>(p.num_dims);
  std::vector<float> out(data.num_rows * m.model.num_outputs());
  m.model.predict(data.values, data.num_rows, out);
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (!std::isfinite(out[i])) {
      raise("the model gives a non-finite output for row {} of '{}' (dataset row {}); its weights or this row's features are broken",
            i / m.model.num_outputs(), reader.path().string(), data.rows[i / m.model.num_outputs()]);
    }
  }
  p.positions_est.resize(data.num_rows * d);
  if (m.spec.network.output == nn::output_kind::probmap) {
    const std::size_t k = m.grid.size();
    p.num_grid_points = k;
    p.grid_points = m.grid.points;
    p.probmaps = out;
    p.variance.resize(data.num_rows * d);
    for (std::size_t i = 0; i < data.num_rows; ++i) {
      grid::map_moments(m.grid, std::span<const float>(out.data() + i * k, k),
                        std::span<double>(p.positions_est.data() + i * d, d), std::span<double>(p.variance.data() + i * d, d));
    }
    if (covariance == stated_covariance::calibrated) {
      eval::calibrate(m.calibration, p.variance);
      p.variance_scale = m.calibration.variance_scale;
    }
  } else {
    for (std::size_t i = 0; i < out.size(); ++i) p.positions_est[i] = out[i];
  }
  return p;
}

}  // namespace csipos::model
