// SPDX-License-Identifier: MIT
#include "csipos/model/model.h"
#include "csipos/model/held_back_rows.h"
#include "predict_rows_impl.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "csipos/core/error.h"

#include <algorithm>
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

namespace {

// predict, on the usable rows that `keep` (a dataset row number) accepts.
template <typename Keep>
io::prediction_file predict_kept(const trained_model& m, const io::dataset_reader& reader, int threads, stated_covariance covariance,
                                 Keep keep) {
  check_compatible(m, reader);
  auto data = pipeline::extract_features(reader, m.spec.input, threads);
  std::size_t w = 0;
  for (std::size_t i = 0; i < data.num_rows; ++i) {
    if (!keep(data.rows[i])) continue;
    if (w != i) {
      std::copy_n(data.values.begin() + static_cast<std::ptrdiff_t>(i * data.num_features), data.num_features,
                  data.values.begin() + static_cast<std::ptrdiff_t>(w * data.num_features));
      data.rows[w] = data.rows[i];
    }
    ++w;
  }
  data.num_rows = w;
  data.values.resize(w * data.num_features);
  data.rows.resize(w);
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

}  // namespace

io::prediction_file predict(const trained_model& m, const io::dataset_reader& reader, int threads, stated_covariance covariance) {
  return predict_kept(m, reader, threads, covariance, [](std::int64_t) { return true; });
}

io::prediction_file predict_held_back(const trained_model& m, const io::dataset_reader& reader, int threads,
                                      stated_covariance covariance) {
  const auto& ranges = m.calibration_rows;
  if (ranges.empty()) {
    raise("the model held no rows back from training (trained with --calibration-fraction 0, on too few rows, or before csipos "
          "held rows back): there are no held-back rows to predict");
  }
  const auto hash = io::dataset_fingerprint(reader, m.fingerprint_version);
  if (!m.dataset_fingerprint.ends_with(": " + hash)) {
    raise("'{}' is not the dataset the model trained on ({}): its held-back rows are rows of that one", reader.path().string(),
          m.dataset_fingerprint);
  }
  auto p = predict_kept(m, reader, threads, covariance, [&ranges](std::int64_t row) { return range_of(ranges, row) >= 0; });
  p.held_back = true;
  return p;
}

}  // namespace csipos::model
