// SPDX-License-Identifier: MIT
#include "csipos/model/model.h"
#include "predict_rows_impl.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "csipos/core/error.h"

#include <cmath>

namespace csipos::model {

void predict_rows(const trained_model& m, std::span<const float> features, std::span<const std::int64_t> rows, int num_dims,
                  const std::string& file, io::prediction_file& p) {
  const std::size_t n = rows.size(), d = static_cast<std::size_t>(num_dims), outputs = m.model.num_outputs();
  const bool probmap = m.spec.network.output == nn::output_kind::probmap;
  std::vector<float> coordinates;
  std::vector<float>& out = probmap ? p.probmaps : coordinates;  // maps go straight into the file
  out.resize(n * outputs);
  m.model.predict(features, n, out);
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (!std::isfinite(out[i])) {
      raise("the model gives a non-finite output for row {} of '{}' (dataset row {}); its weights or this row's features are broken",
            i / outputs, file, rows[i / outputs]);
    }
  }
  p.num_dims = num_dims;
  p.num_rows = n;
  p.source_rows.assign(rows.begin(), rows.end());
  p.positions_est.resize(n * d);
  if (!probmap) {
    for (std::size_t i = 0; i < out.size(); ++i) p.positions_est[i] = out[i];
    return;
  }
  const std::size_t k = m.grid.size();
  p.num_grid_points = k;
  p.grid_points = m.grid.points;
  p.variance.resize(n * d);
  for (std::size_t i = 0; i < n; ++i) {
    grid::map_moments(m.grid, std::span<const float>(out).subspan(i * k, k), std::span<double>(p.positions_est).subspan(i * d, d),
                      std::span<double>(p.variance).subspan(i * d, d));
  }
}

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
  p.num_dropped = data.num_dropped;
  p.source = reader.path().string();
  p.source_fingerprint = io::dataset_fingerprint(reader);
  // The receiver as this dataset names it (a model from before names held an index).
  p.receiver = pipeline::named_selection(m.spec.input, reader.header(), p.source).receiver();
  predict_rows(m, data.values, data.rows, reader.header().num_dims, p.source, p);
  const auto& calibration = stated_calibration(m, covariance);
  eval::calibrate(calibration, p.variance);
  p.variance_scale = calibration.variance_scale;
  return p;
}

}  // namespace csipos::model
