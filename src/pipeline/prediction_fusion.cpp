// SPDX-License-Identifier: MIT
#include "csipos/pipeline/prediction_fusion.h"

#include "csipos/core/check.h"
#include "csipos/core/error.h"
#include "csipos/core/units.h"
#include "csipos/grid/refine.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <unordered_map>

namespace csipos::pipeline {

aligned_rows align_rows(std::span<const io::prediction_file> inputs) {
  CSIPOS_CHECK(!inputs.empty());
  std::vector<std::unordered_map<std::int64_t, std::size_t>> where(inputs.size());
  for (std::size_t b = 0; b < inputs.size(); ++b) {
    for (std::size_t i = 0; i < inputs[b].num_rows; ++i) where[b].emplace(inputs[b].source_rows[i], i);
  }
  aligned_rows a;
  a.row_index.resize(inputs.size());
  std::vector<std::int64_t> rows(inputs[0].source_rows.begin(), inputs[0].source_rows.end());
  std::sort(rows.begin(), rows.end());
  for (const auto row : rows) {
    bool everywhere = true;
    for (std::size_t b = 1; b < inputs.size() && everywhere; ++b) everywhere = where[b].contains(row);
    if (!everywhere) continue;
    a.source_rows.push_back(row);
    for (std::size_t b = 0; b < inputs.size(); ++b) a.row_index[b].push_back(where[b].at(row));
  }
  return a;
}

void check_fusable(std::span<const io::prediction_file> inputs, std::span<const std::string> names,
                   fusion::method method) {
  CSIPOS_CHECK(names.size() == inputs.size());
  if (inputs.empty()) raise("fusion needs at least one predictions file");
  const auto& first = inputs[0];
  const bool maps = fusion::reads_maps(method);
  for (std::size_t b = 0; b < inputs.size(); ++b) {
    const auto& p = inputs[b];
    if (p.num_dims != first.num_dims) {
      raise("'{}' has {}-D positions but '{}' has {}-D", names[b], p.num_dims, names[0], first.num_dims);
    }
    if (maps && p.probmaps.empty()) {
      raise("'{}' has no probability maps (a coordinate model's, or a fusion's output); {} fusion needs maps", names[b],
            fusion::paper_label(method));
    }
    if (method == fusion::method::gaussian_conflation && p.variance.empty()) {
      raise("'{}' has no variances (a coordinate model's); {} weighs by them", names[b],
            fusion::paper_label(method));
    }
    // The conflations' moments too are of their grid (its extent and spacing): one grid for all.
    if (method != fusion::method::averaging && p.grid_points != first.grid_points) {
      raise("'{}' and '{}' have maps on different grids ({} and {} points); {} needs one grid",
            names[0], names[b], first.num_grid_points, p.num_grid_points, fusion::paper_label(method));
    }
  }
}

std::vector<float> stacked_maps(std::span<const io::prediction_file> inputs, const aligned_rows& rows) {
  const std::size_t k = inputs[0].num_grid_points, b_count = inputs.size();
  std::vector<float> out(rows.source_rows.size() * b_count * k);
  for (std::size_t i = 0; i < rows.source_rows.size(); ++i) {
    for (std::size_t b = 0; b < b_count; ++b) {
      const float* src = inputs[b].probmaps.data() + rows.row_index[b][i] * k;
      std::copy_n(src, k, out.data() + (i * b_count + b) * k);
    }
  }
  return out;
}

io::prediction_file refine_predictions(const io::prediction_file& p, int factor, const std::string& name) {
  if (factor < 1 || factor > 16) raise("refinement factor {}: must be in [1, 16]", factor);
  if (factor == 1) return p;
  if (p.probmaps.empty()) raise("'{}' has no probability maps to refine (a coordinate model)", name);
  const auto coarse = grid::recognise_regular(p.grid_points, p.num_dims);
  if (!coarse) raise("'{}' has maps on an irregular grid; only regular grids can be refined", name);
  std::size_t fine_points = 1;
  for (const int n : coarse->shape) {
    if ((n - 1) * factor + 1 > 1000) raise("refinement factor {}: '{}' would have {} points along an axis (at most 1,000)", factor, name, (n - 1) * factor + 1);
    fine_points *= static_cast<std::size_t>((n - 1) * factor + 1);
  }
  if (fine_points > 250'000) {
    raise("refinement factor {}: '{}' has a {}-point grid; refined it would have {} points (at most 250,000)", factor, name,
          coarse->size(), fine_points);
  }
  const auto fine = grid::refined(*coarse, factor);
  const std::size_t k = coarse->size(), kf = fine.size(), d = static_cast<std::size_t>(p.num_dims);
  io::prediction_file out = p;
  out.grid_points = fine.points;
  out.num_grid_points = kf;
  out.probmaps.assign(p.num_rows * kf, 0.0f);
  out.variance.assign(p.num_rows * d, 0.0);
  const grid::map_interpolation to_fine(*coarse, fine);
  for (std::size_t i = 0; i < p.num_rows; ++i) {
    const std::span<float> map(out.probmaps.data() + i * kf, kf);
    to_fine.apply(std::span<const float>(p.probmaps.data() + i * k, k), map);
    grid::map_moments(fine, map, std::span<double>(out.positions_est.data() + i * d, d), std::span<double>(out.variance.data() + i * d, d));
  }
  // The finer map spreads as the coarse one did: its calibration carries over (floored as
  // eval::calibrate floors).
  if (p.variance_scale != 1.0) {
    for (double& v : out.variance) v = p.variance_scale * std::max(v, min_variance_m2);
  }
  return out;
}

io::prediction_file ensemble_mean(std::span<const io::prediction_file> members, std::span<const std::string> names) {
  CSIPOS_CHECK(names.size() == members.size() && !members.empty());
  for (std::size_t b = 0; b < members.size(); ++b) {
    if (members[b].probmaps.empty()) raise("ensemble: '{}' has no probability maps to average", names[b]);
    if (members[b].grid_points != members[0].grid_points) {
      raise("ensemble: '{}' and '{}' have maps on different grids", names[0], names[b]);
    }
  }
  const auto rows = align_rows(members);
  const auto& first = members[0];
  const std::size_t k = first.num_grid_points, d = static_cast<std::size_t>(first.num_dims), n = rows.source_rows.size();
  io::prediction_file out = first;
  out.num_rows = n;
  out.source_rows = rows.source_rows;
  out.probmaps.assign(n * k, 0.0f);
  out.positions_est.assign(n * d, 0.0);
  out.variance.assign(n * d, 0.0);
  grid::grid g;
  g.num_dims = first.num_dims;
  g.points = first.grid_points;
  const double inv = 1.0 / static_cast<double>(members.size());
  std::vector<double> sum(k);
  for (std::size_t i = 0; i < n; ++i) {
    std::fill(sum.begin(), sum.end(), 0.0);
    for (std::size_t b = 0; b < members.size(); ++b) {
      const float* p = members[b].probmaps.data() + rows.row_index[b][i] * k;
      for (std::size_t j = 0; j < k; ++j) sum[j] += p[j];
    }
    const std::span<float> map(out.probmaps.data() + i * k, k);
    for (std::size_t j = 0; j < k; ++j) map[j] = static_cast<float>(sum[j] * inv);
    grid::map_moments(g, map, std::span<double>(out.positions_est.data() + i * d, d), std::span<double>(out.variance.data() + i * d, d));
  }
  // Seeds of one network are calibrated alike; their mean map is as wide as theirs, or wider by
  // their disagreement: the members' mean scale, not a fitted one (the mean map has none).
  double scale = 0.0;
  for (const auto& m : members) scale += m.variance_scale * inv;
  out.variance_scale = scale;
  if (scale != 1.0) {
    for (double& v : out.variance) v = scale * std::max(v, min_variance_m2);
  }
  return out;
}

fused_predictions fuse_predictions(std::span<const io::prediction_file> inputs, fusion::method rule, fusion::fuse_context context) {
  CSIPOS_CHECK(!inputs.empty());
  fusion::validate(context.conflation);
  const auto rows = align_rows(inputs);
  const auto d = static_cast<std::size_t>(inputs[0].num_dims);
  const std::size_t n = rows.source_rows.size(), b_count = inputs.size(), k = inputs[0].num_grid_points;
  fused_predictions f;
  auto& out = f.predictions;
  out.method = fmt::format("{} NN, {}", b_count, fusion::paper_label(rule));
  out.variance_scale = 1.0;  // the rule's own spread of calibrated inputs, not a map's scaled
  out.num_dims = inputs[0].num_dims;
  out.num_rows = n;
  out.source_rows = rows.source_rows;
  out.positions_est.resize(n * d);
  out.variance.resize(n * d);
  grid::grid g;
  g.num_dims = inputs[0].num_dims;
  g.points = inputs[0].grid_points;
  context.grid = &g;
  context.num_dims = inputs[0].num_dims;
  std::vector<fusion::estimate> estimates(b_count);
  std::vector<float> stacked(b_count * k);  // the sample's maps one after the other: fused in place
  const bool keeps_map = fusion::gives_map(rule), maps = fusion::reads_maps(rule);
  // Averaging's spread sums the inputs' variances: with one unknown (a coordinate model's), the
  // fused file has none rather than a spread too small.
  const bool all_variances = std::all_of(inputs.begin(), inputs.end(), [](const auto& p) { return !p.variance.empty(); });
  if (keeps_map) {
    out.num_grid_points = k;
    out.grid_points = inputs[0].grid_points;
    out.probmaps.resize(n * k);
  }
  if (rule == fusion::method::nn_fusion) {
    const auto* nn = context.nn;
    if (nn == nullptr) raise("nn fusion needs trained weights");
    if (nn->num_maps() != b_count || nn->num_grid_points() != k || nn->num_dims() != inputs[0].num_dims) {
      raise("nn fusion weights are for {} maps of {} points, the inputs are {} maps of {}", nn->num_maps(),
            nn->num_grid_points(), b_count, k);
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t b = 0; b < b_count; ++b) {
      const std::size_t r = rows.row_index[b][i];
      auto& e = estimates[b];
      std::copy_n(inputs[b].positions_est.data() + r * d, d, e.mean.begin());
      for (std::size_t j = 0; j < d; ++j) e.covariance[j * d + j] = inputs[b].variance.empty() ? 0.0 : inputs[b].variance[r * d + j];
      e.map_covariance_scale = inputs[b].variance_scale;
      if (maps) {
        std::copy_n(inputs[b].probmaps.data() + r * k, k, stacked.data() + b * k);
        e.map = std::span<const float>(stacked.data() + b * k, k);
      }
    }
    const auto fused = fusion::fuse(rule, estimates, context, keeps_map ? std::span<float>(out.probmaps.data() + i * k, k) : std::span<float>());
    std::copy_n(fused.position.begin(), d, out.positions_est.data() + i * d);
    fusion::diagonal(fused, out.num_dims, std::span<double>(out.variance.data() + i * d, d));
    f.num_floored += fused.floored;
  }
  // NN fusion's spread is its layer's error covariance, when the context carries it.
  if ((rule == fusion::method::nn_fusion && context.nn_covariance.empty()) || !all_variances) out.variance.clear();
  return f;
}

}  // namespace csipos::pipeline
