// SPDX-License-Identifier: MIT
#include "csipos/model/model.h"

#include "csipos/core/error.h"
#include "csipos/core/fields.h"
#include "csipos/model/held_back_rows.h"
#include "csipos/pipeline/augmented_features.h"
#include "predict_rows_impl.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

namespace csipos::model {
namespace {

// Moves the rows `held` (ascending) of a row-major array of `width` columns to its end, the
// other rows keeping their order. Only the held rows are copied aside: the other rows only move
// forward, in place.
template <typename T>
void move_rows_to_end(std::vector<T>& rows, std::size_t width, std::span<const std::size_t> held) {
  std::vector<T> aside;
  aside.reserve(held.size() * width);
  std::size_t kept = 0, next = 0;
  for (std::size_t i = 0; i * width < rows.size(); ++i) {
    const auto from = rows.begin() + static_cast<std::ptrdiff_t>(i * width);
    if (next < held.size() && held[next] == i) {
      aside.insert(aside.end(), from, from + static_cast<std::ptrdiff_t>(width));
      ++next;
      continue;
    }
    if (kept != i) std::copy_n(from, width, rows.begin() + static_cast<std::ptrdiff_t>(kept * width));
    ++kept;
  }
  std::copy(aside.begin(), aside.end(), rows.begin() + static_cast<std::ptrdiff_t>(kept * width));
}

// The training dataset's name and content identity, recorded in the checkpoint.
std::string fingerprint(const io::dataset_reader& reader) {
  return fmt::format("{}: {}", reader.path().filename().string(), io::dataset_fingerprint(reader));
}

}  // namespace

trained_model train_model(const io::dataset_reader& reader, const model_spec& spec_as_given,
                          const std::function<void(const nn::epoch_report&)>& progress) {
  validate(spec_as_given);
  const auto& h = reader.header();
  // The model names its AP as the dataset does, whichever way the spec named it.
  model_spec spec = spec_as_given;
  spec.input = pipeline::named_selection(spec.input, h, reader.path().string());
  auto data = pipeline::extract_features(reader, spec.input, spec.training.threads);
  if (data.num_rows == 0) raise("'{}' has no usable rows for training", reader.path().string());

  grid::grid g;
  std::vector<float> targets;
  grid::target_counts counts;
  // Moved, not copied: the feature matrix is the largest allocation of a run (N x F floats).
  std::vector<double> positions = std::move(data.positions);
  std::vector<float> values = std::move(data.values);
  std::vector<std::int64_t> source_rows = std::move(data.rows);
  const std::size_t f = data.num_features, d = static_cast<std::size_t>(h.num_dims);
  const bool probmap = spec.network.output == nn::output_kind::probmap;
  // The held-back rows: the usable ones among the last rows of each stretch of the file (a
  // campaign in time order, held_back_rows.h), chosen before anything else looks at the truths,
  // so the calibration sees the network on rows it never trained on - rows whose truth lies off
  // the grid included (a test set has them too). The stretches are of the file's rows, not of
  // the usable ones: every network of one survey (each AP and TX antenna drops its own unusable
  // rows) then holds back the same packets, and a fusion rule is calibrated on the rows they all
  // held back. Coordinate models state no covariance, and too few rows would calibrate on noise:
  // those hold nothing back. The held rows move to the end of the arrays, the training rows
  // keeping their order.
  std::vector<std::size_t> held, file_held;
  if (probmap) {
    const std::size_t file_rows = reader.num_samples();
    const auto wanted = static_cast<std::size_t>(std::llround(spec.training.calibration_fraction * static_cast<double>(file_rows)));
    file_held = held_back_rows(file_rows, std::min(wanted, file_rows), spec.training.calibration_stretches);
    for (std::size_t i = 0, k = 0; i < data.num_rows; ++i) {
      const auto row = static_cast<std::size_t>(source_rows[i]);
      while (k < file_held.size() && file_held[k] < row) ++k;
      if (k < file_held.size() && file_held[k] == row) held.push_back(i);
    }
    if (held.size() < eval::min_calibration_rows || held.size() >= data.num_rows) held.clear();
  }
  const std::size_t num_held = held.size();
  std::size_t num_fit = data.num_rows - num_held;
  if (num_held > 0) {
    move_rows_to_end(values, data.num_features, held);
    move_rows_to_end(positions, static_cast<std::size_t>(h.num_dims), held);
    move_rows_to_end(source_rows, 1, held);
  }
  if (probmap) {
    // The grid and the targets from the training part only: the held-back truths stay unseen.
    g = pipeline::make_grid(spec.grid, h, std::span<const double>(positions).first(num_fit * d));
    const grid::target_builder builder(g, spec.targets);
    targets.assign(num_fit * g.size(), 0.0f);
    std::vector<std::uint8_t> kept(num_fit);
    counts = builder.targets(std::span<const double>(positions).first(num_fit * d), targets, kept);
    // Not one position inside the grid's hull: the grid is of another area than the positions (a
    // header's target area that is not the room's), and every target would sit on its edge.
    if (counts.inside == 0) {
      const auto dims = static_cast<std::size_t>(g.num_dims);
      std::vector<double> lo(dims, std::numeric_limits<double>::infinity()), hi(dims, -std::numeric_limits<double>::infinity());
      for (std::size_t k = 0; k < g.points.size(); ++k) {
        lo[k % dims] = std::min(lo[k % dims], g.points[k]);
        hi[k % dims] = std::max(hi[k % dims], g.points[k]);
      }
      raise("none of the {} positions of '{}' lies inside the grid's hull (the grid spans [{}] to [{}] m): a grid or target area of "
            "another area than the positions",
            num_fit, reader.path().string(), fmt::join(lo, ", "), fmt::join(hi, ", "));
    }
    if (counts.rejected > 0) {  // drop rejected training rows; the held-back ones follow them as they are
      std::size_t w = 0;
      for (std::size_t i = 0; i < num_fit + num_held; ++i) {
        if (i < num_fit && !kept[i]) continue;
        std::copy_n(values.begin() + i * f, f, values.begin() + w * f);
        if (i < num_fit) std::copy_n(targets.begin() + i * g.size(), g.size(), targets.begin() + w * g.size());
        std::copy_n(positions.begin() + i * d, d, positions.begin() + w * d);
        source_rows[w] = source_rows[i];
        ++w;
      }
      num_fit = w - num_held;
      values.resize(w * f);
      targets.resize(num_fit * g.size());
      positions.resize(w * d);
      source_rows.resize(w);
    }
  }
  const std::size_t outputs = spec.network.output == nn::output_kind::probmap ? g.size() : static_cast<std::size_t>(h.num_dims);
  const auto& ap = h.aps[pipeline::first_ap(spec.input, h, reader.path().string())];
  trained_model m{model_card{.spec = spec,
                  .grid = g,
                  .num_subcarriers = h.numerology.num_subcarriers,
                  .num_rx = ap.num_rx,
                  .num_tx = ap.num_tx,
                  .num_aps = static_cast<int>(h.aps.size()),
                  .used_subcarriers = h.numerology.used_subcarriers,
                  .subcarrier_spacing_hz = h.numerology.subcarrier_spacing_hz,
                  .carrier_hz = h.numerology.carrier_hz,
                  .dataset_fingerprint = fingerprint(reader),
                  .fingerprint_version = io::fingerprint_version,
                  .scenario = h.scenario,
                  .area_min_m = h.area_min_m,
                  .area_max_m = h.area_max_m,
                  .report = {},
                  .target_counts = counts,
                  .calibration = {},
                  .calibration_rows = {}},
                  nn::positioning_model(spec.network, f, outputs, g.points, spec.training.seed), {}};
  nn::training_data td{num_fit,
                       f,
                       std::span<const float>(values).first(num_fit * f),
                       targets,
                       std::span<const double>(positions).first(num_fit * d),
                       h.num_dims,
                       {}};
  std::unique_ptr<pipeline::augmented_features> augmenter;
  if (spec.augmentation.enabled) {
    // The training rows only: they ascend (the held-back rows follow them), as the augmenter reads
    // the rows' CSI in dataset order, and only they are refreshed.
    augmenter = std::make_unique<pipeline::augmented_features>(reader, spec.input, spec.augmentation, spec.training.seed,
                                                               spec.training.threads, std::span<const std::int64_t>(source_rows).first(num_fit),
                                                               std::span<const float>(values).first(num_fit * f));
    td.refresh = [&](int epoch, std::span<const std::int64_t> rows, std::span<float> out) {
      augmenter->features(epoch, rows, out);
    };
  }
  m.report = m.model.train(td, spec.training, progress);
  if (num_held > 0) {
    auto& p = m.held_back;
    p.source = reader.path().string();
    p.source_fingerprint = io::dataset_fingerprint(reader);
    p.receiver = spec.input.receiver();
    predict_rows(m, std::span<const float>(values).subspan(num_fit * f), std::span<const std::int64_t>(source_rows).subspan(num_fit),
                 h.num_dims, p.source, p);
    m.calibration =
        eval::fit_variance_calibration(p.positions_est, std::span<const double>(positions).subspan(num_fit * d), p.variance, h.num_dims);
    m.calibration_rows = row_ranges(std::vector<std::int64_t>(file_held.begin(), file_held.end()));
  }
  return m;
}

}  // namespace csipos::model
