// SPDX-License-Identifier: MIT
#include "csipos/eval/locator.h"

#include "csipos/core/check.h"
#include "csipos/core/error.h"
#include "csipos/fusion/averaging.h"
#include "csipos/fusion/gaussian_conflation.h"

#include <cmath>
#include <limits>

namespace csipos::eval {

struct locator::network_slot {
  explicit network_slot(trained_model m) : model(std::move(m)) {}
  trained_model model;
  std::unique_ptr<chunk_feature_extractor> extractor;
  nn::dense_network dense;
  // Scratch reused across calls (a locator is used from one thread at a time).
  mutable chunk_feature_extractor::rows rows;
  mutable std::vector<float> out;
};

locator::locator(std::vector<trained_model> models, const io::dataset_header& header, const locator_config& config,
                 std::optional<fusion::linear_fusion> nn)
    : config_(config), nn_(std::move(nn)), num_dims_(header.num_dims) {
  if (models.empty()) raise("locator: no networks");
  if (config.threads < 1) raise("locator_config::threads = {}; must be >= 1", config.threads);
  fusion::validate(config.conflation);
  for (auto& m : models) {
    auto n = std::make_unique<network_slot>(std::move(m));
    n->extractor = make_feature_extractor(n->model.spec, header, "the locator's input", config.threads);
    if (n->extractor->num_features() != n->model.model.num_features()) {
      raise("locator: a network expects {} features, the data gives {}", n->model.model.num_features(),
            n->extractor->num_features());
    }
    n->dense = n->model.model.to_dense(config.precision);
    nets_.push_back(std::move(n));
  }
  const bool fusing = nets_.size() > 1;
  if (fusing && config.method != fusion::method::averaging) {
    for (const auto& n : nets_) {
      if (n->model.spec.network.output != nn::output_kind::probmap) {
        raise("locator: {} fusion needs probability-map networks", fusion::paper_label(config.method));
      }
      if (n->model.grid.points != nets_[0]->model.grid.points) {
        raise("locator: {} fusion needs every network on one grid", fusion::paper_label(config.method));
      }
    }
  }
  if (fusing && config.method == fusion::method::nn_fusion &&
      (!nn_ || nn_->num_maps() != nets_.size() || nn_->num_grid_points() != nets_[0]->model.grid.size())) {
    raise("locator: NN fusion needs trained weights for {} maps of {} points", nets_.size(), nets_[0]->model.grid.size());
  }
}

locator::~locator() = default;

void locator::locate(const io::dataset_chunk& chunk, std::span<double> x, std::span<double> variance) const {
  const std::size_t n = chunk.num_samples, d = static_cast<std::size_t>(num_dims_), b_count = nets_.size();
  CSIPOS_CHECK(x.size() == n * d && variance.size() == n * d);
  for (const auto& slot : nets_) {
    slot->extractor->extract(chunk, slot->rows);
    slot->out.resize(n * slot->dense.num_outputs());
    slot->dense.forward(slot->rows.values, n, slot->out, config_.threads);
  }
  const std::size_t k = nets_[0]->model.grid.size();
  std::vector<double> means(b_count * d), variances(b_count * d), cov(d * d);
  std::vector<float> stacked(b_count * k), fused(k);
  for (std::size_t i = 0; i < n; ++i) {
    bool usable = true;
    for (std::size_t b = 0; b < b_count; ++b) usable = usable && nets_[b]->rows.keep[i];
    const std::span<double> xi(x.data() + i * d, d), vi(variance.data() + i * d, d);
    if (!usable) {
      std::fill(xi.begin(), xi.end(), std::numeric_limits<double>::quiet_NaN());
      std::fill(vi.begin(), vi.end(), std::numeric_limits<double>::quiet_NaN());
      continue;
    }
    for (std::size_t b = 0; b < b_count; ++b) {
      const auto& slot = *nets_[b];
      const std::size_t outputs = slot.dense.num_outputs();
      const std::span<const float> o(slot.out.data() + i * outputs, outputs);
      const std::span<double> mean(means.data() + b * d, d);
      if (slot.model.spec.network.output == nn::output_kind::probmap) {
        grid::expected_location(slot.model.grid, o, mean);
        grid::covariance(slot.model.grid, o, cov);
        for (std::size_t a = 0; a < d; ++a) variances[b * d + a] = cov[a * d + a];
        if (k == outputs) std::copy(o.begin(), o.end(), stacked.begin() + static_cast<std::ptrdiff_t>(b * k));
      } else {
        for (std::size_t a = 0; a < d; ++a) mean[a] = o[a], variances[b * d + a] = 0.0;
      }
    }
    if (b_count == 1) {
      std::copy(means.begin(), means.end(), xi.begin());
      std::copy(variances.begin(), variances.end(), vi.begin());
      continue;
    }
    switch (config_.method) {
      case fusion::method::averaging:
        fusion::average_means(means, num_dims_, xi);
        for (std::size_t a = 0; a < d; ++a) {
          double s = 0.0;
          for (std::size_t b = 0; b < b_count; ++b) s += variances[b * d + a];
          vi[a] = s / static_cast<double>(b_count * b_count);
        }
        break;
      case fusion::method::gaussian_conflation:
        fusion::gaussian_conflation(means, variances, num_dims_, xi, vi);
        break;
      case fusion::method::probability_conflation:
        fusion::conflate_maps(stacked, b_count, config_.conflation, fused);
        grid::expected_location(nets_[0]->model.grid, fused, xi);
        grid::covariance(nets_[0]->model.grid, fused, cov);
        for (std::size_t a = 0; a < d; ++a) vi[a] = cov[a * d + a];
        break;
      case fusion::method::nn_fusion:
        nn_->apply(stacked, xi);
        std::fill(vi.begin(), vi.end(), 0.0);
        break;
    }
  }
}

}  // namespace csipos::eval
