// SPDX-License-Identifier: MIT
#include "csipos/model/locator.h"

#include "csipos/core/check.h"
#include "csipos/core/error.h"
#include "csipos/fusion/fuse.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace csipos::model {

// Features shared by the per-TX networks of one AP: the extractor computes every TX antenna's
// vector anyway, so it runs once per AP and each network reads its TX antenna's slice.
struct locator::shared_features {
  pipeline::feature_selection selection;  // one AP, every TX antenna
  std::unique_ptr<pipeline::chunk_feature_extractor> extractor;
  pipeline::chunk_feature_extractor::rows rows;
};

struct locator::network_slot {
  explicit network_slot(std::shared_ptr<const inference_model> m) : model(std::move(m)) {}
  std::shared_ptr<const inference_model> model;
  std::unique_ptr<pipeline::chunk_feature_extractor> extractor;  // when not shared
  std::optional<std::size_t> shared;                   // index into shared_, when shared
  std::size_t offset = 0;                              // of this network's slice in the shared row
  nn::dense_network dense;
  // Buffers reused across calls (locate is not const: one thread at a time).
  pipeline::chunk_feature_extractor::rows rows;
  std::vector<float> input, out;
};

namespace {

}  // namespace

locator::locator(std::vector<inference_model> models, const io::dataset_header& header, const locator_config& config,
                 std::optional<fusion::linear_fusion> nn, std::vector<double> nn_covariance)
    : config_(config), nn_(std::move(nn)), nn_covariance_(std::move(nn_covariance)), num_dims_(header.num_dims) {
  // Owned: each network's layers move into its inference form instead of being copied (a
  // paper-sized network is 8 MB of weights, a tenth of the agent's start-up to copy).
  std::vector<std::shared_ptr<const inference_model>> cards;
  std::vector<nn::dense_network> dense;
  for (auto& m : models) {
    if (!m.layers.empty()) dense.push_back(nn::dense_network(std::move(m.layers), m.spec.network.output, config.precision));
    m.layers.clear();
    cards.push_back(std::make_shared<const inference_model>(std::move(m)));
  }
  if (dense.size() != cards.size()) raise("locator: a network has no layers");
  init(std::move(cards), std::move(dense), header);
}

locator::locator(std::vector<std::shared_ptr<const inference_model>> models, const io::dataset_header& header,
                 const locator_config& config, std::optional<fusion::linear_fusion> nn, std::vector<double> nn_covariance)
    : config_(config), nn_(std::move(nn)), nn_covariance_(std::move(nn_covariance)), num_dims_(header.num_dims) {
  std::vector<nn::dense_network> dense;
  for (const auto& m : models) {
    if (!m) raise("locator: a network is missing (null)");
    dense.push_back(m->network(config.precision));
  }
  init(std::move(models), std::move(dense), header);
}

void locator::init(std::vector<std::shared_ptr<const inference_model>> models, std::vector<nn::dense_network> dense,
                   const io::dataset_header& header) {
  const auto& config = config_;
  if (models.empty()) raise("locator: no networks");
  if (config.threads < 1) raise("locator_config::threads = {}; must be >= 1", config.threads);
  fusion::validate(config.conflation);
  for (std::size_t b = 0; b < models.size(); ++b) {
    auto n = std::make_unique<network_slot>(std::move(models[b]));
    n->dense = std::move(dense[b]);
    const auto& spec = n->model->spec;
    // One thread per extractor: locate() runs extractors and networks in parallel instead.
    std::size_t features = 0;
    const auto& in = spec.input;
    if (in.ap && in.tx) {
      pipeline::feature_selection all_tx = in;
      all_tx.tx.reset();
      all_tx.features.per_tx = true;  // the same per-TX normalisation a single-TX network sees
      auto it = std::find_if(shared_.begin(), shared_.end(), [&](const auto& sf) { return sf->selection == all_tx; });
      if (it == shared_.end()) {
        auto sf = std::make_unique<shared_features>();
        sf->selection = all_tx;
        sf->extractor = std::make_unique<pipeline::chunk_feature_extractor>(header, "the locator's input", all_tx, 1);
        shared_.push_back(std::move(sf));
        it = shared_.end() - 1;
      }
      n->shared = static_cast<std::size_t>(it - shared_.begin());
      const auto& x = *shared_[*n->shared]->extractor;
      features = x.features_per_tx(0);
      n->offset = static_cast<std::size_t>(*in.tx) * features;
    } else {
      n->extractor = std::make_unique<pipeline::chunk_feature_extractor>(header, "the locator's input", in, 1);
      features = n->extractor->num_features();
    }
    if (features != n->dense.num_features()) {
      raise("locator: a network expects {} features, the data gives {}{}", n->dense.num_features(), features,
            features::taps_hint(in.features, header.numerology));
    }
    const bool probmap = spec.network.output == nn::output_kind::probmap;
    const auto dims = probmap ? static_cast<std::size_t>(n->model->grid.num_dims) : n->dense.num_outputs();
    if (dims != static_cast<std::size_t>(header.num_dims)) {
      raise("locator: a network's positions are {}-D, the data's {}-D", dims, header.num_dims);
    }
    nets_.push_back(std::move(n));
  }
  const bool fusing = nets_.size() > 1;
  if (fusing && config.method != fusion::method::averaging) {
    for (const auto& n : nets_) {
      if (n->model->spec.network.output != nn::output_kind::probmap) {
        raise("locator: {} fusion needs probability-map networks", fusion::paper_label(config.method));
      }
      if (n->model->grid.points != nets_[0]->model->grid.points) {
        raise("locator: {} fusion needs every network on one grid", fusion::paper_label(config.method));
      }
    }
  }
  if (fusing && config.method == fusion::method::nn_fusion &&
      (!nn_ || nn_->num_maps() != nets_.size() || nn_->num_grid_points() != nets_[0]->model->grid.size())) {
    raise("locator: NN fusion needs trained weights for {} maps of {} points", nets_.size(), nets_[0]->model->grid.size());
  }
  const auto d = static_cast<std::size_t>(num_dims_);
  if (!nn_covariance_.empty() && nn_covariance_.size() != d * d) {
    raise("locator: NN fusion's error covariance has {} values; a {}-D fix needs {}", nn_covariance_.size(), d, d * d);
  }
}

locator::~locator() = default;

void locator::run_networks(const io::dataset_chunk& chunk) {
  const std::size_t n = chunk.num_samples;
  // The networks run side by side, each on one thread: a batch-1 pass is a chain of small
  // GEMVs, and splitting each of them across threads costs more in fork/join barriers (24 per
  // sample for four networks) than it gains. A single network gets all the threads.
  const int outer = std::min<int>(config_.threads, static_cast<int>(nets_.size()));
  const int inner = nets_.size() == 1 ? config_.threads : 1;
  const int outer_shared = std::min<int>(config_.threads, static_cast<int>(shared_.size()));
#pragma omp parallel for num_threads(outer_shared) schedule(static) if (outer_shared > 1)
  for (std::size_t k = 0; k < shared_.size(); ++k) shared_[k]->extractor->extract(chunk, shared_[k]->rows);
#pragma omp parallel for num_threads(outer) schedule(static) if (outer > 1)
  for (std::size_t b = 0; b < nets_.size(); ++b) {
    auto& slot = *nets_[b];
    const std::size_t f = slot.dense.num_features();
    std::span<const float> input;
    if (slot.shared) {
      const auto& sf = *shared_[*slot.shared];
      const std::size_t row = sf.rows.values.size() / std::max<std::size_t>(1, n);
      slot.rows.keep = sf.rows.keep;
      if (n == 1) {
        input = std::span<const float>(sf.rows.values).subspan(slot.offset, f);
      } else {
        slot.input.resize(n * f);
        for (std::size_t i = 0; i < n; ++i) {
          std::copy_n(sf.rows.values.begin() + static_cast<std::ptrdiff_t>(i * row + slot.offset), f,
                      slot.input.begin() + static_cast<std::ptrdiff_t>(i * f));
        }
        input = slot.input;
      }
    } else {
      slot.extractor->extract(chunk, slot.rows);
      input = slot.rows.values;
    }
    slot.out.resize(n * slot.dense.num_outputs());
    slot.dense.forward(input, n, slot.out, inner);
  }
}

void locator::estimate(const io::dataset_chunk& chunk, estimates& out, bool with_maps) {
  const std::size_t n = chunk.num_samples, d = static_cast<std::size_t>(num_dims_), b_count = nets_.size();
  const std::size_t k = nets_[0]->model->grid.size();
  if (with_maps) {
    for (const auto& slot : nets_) {
      if (slot->model->spec.network.output != nn::output_kind::probmap || slot->model->grid.points != nets_[0]->model->grid.points) {
        raise("locator: maps need every network to be a probability map on one grid");
      }
    }
  }
  run_networks(chunk);
  out.means.assign(n * b_count * d, 0.0);
  out.covariances.assign(n * b_count * d * d, 0.0);
  out.usable.assign(n, 1);
  out.maps.assign(with_maps ? n * b_count * k : 0, 0.0f);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t b = 0; b < b_count; ++b) out.usable[i] = out.usable[i] && nets_[b]->rows.keep[i];
    if (!out.usable[i]) continue;
    for (std::size_t b = 0; b < b_count; ++b) {
      const auto& slot = *nets_[b];
      const std::size_t outputs = slot.dense.num_outputs();
      const std::span<const float> o(slot.out.data() + i * outputs, outputs);
      const std::span<double> mean(out.means.data() + (i * b_count + b) * d, d);
      if (slot.model->spec.network.output == nn::output_kind::probmap) {
        const std::span<double> c(out.covariances.data() + (i * b_count + b) * d * d, d * d);
        grid::mean_and_covariance(slot.model->grid, o, mean, c);
        eval::calibrate_covariance(stated_calibration(*slot.model, config_.covariance), c, num_dims_);
        if (with_maps) std::copy(o.begin(), o.end(), out.maps.begin() + static_cast<std::ptrdiff_t>((i * b_count + b) * k));
      } else {
        for (std::size_t a = 0; a < d; ++a) mean[a] = o[a];
      }
    }
  }
}

void locator::locate(const io::dataset_chunk& chunk, std::span<double> x, std::span<double> variance) {
  const std::size_t n = chunk.num_samples, d = static_cast<std::size_t>(num_dims_), b_count = nets_.size();
  CSIPOS_CHECK(x.size() == n * d && variance.size() == n * d);
  run_networks(chunk);
  const std::size_t k = nets_[0]->model->grid.size();
  auto& stacked = maps_;
  estimates_.assign(b_count, {});
  stacked.resize(b_count * k);
  fused_.resize(k);
  fusion::fuse_context context{.num_dims = num_dims_, .grid = &nets_[0]->model->grid, .nn = nn_ ? &*nn_ : nullptr,
                               .nn_covariance = nn_covariance_, .conflation = config_.conflation};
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
      auto& e = estimates_[b];
      if (slot.model->spec.network.output == nn::output_kind::probmap) {
        std::array<double, 3> v{};
        grid::map_moments(slot.model->grid, o, std::span<double>(e.mean.data(), d), std::span<double>(v.data(), d));
        const auto& calibration = stated_calibration(*slot.model, config_.covariance);
        eval::calibrate(calibration, std::span<double>(v.data(), d));
        for (std::size_t a = 0; a < d; ++a) e.covariance[a * d + a] = v[a];
        e.map_covariance_scale = calibration.variance_scale;
        if (k == outputs) {
          std::copy(o.begin(), o.end(), stacked.begin() + static_cast<std::ptrdiff_t>(b * k));
          e.map = std::span<const float>(stacked.data() + b * k, k);
        }
      } else {
        for (std::size_t a = 0; a < d; ++a) e.mean[a] = o[a], e.covariance[a * d + a] = 0.0;
      }
    }
    if (b_count == 1) {
      std::copy_n(estimates_[0].mean.begin(), d, xi.begin());
      for (std::size_t a = 0; a < d; ++a) vi[a] = estimates_[0].covariance[a * d + a];
      continue;
    }
    const auto fused = fusion::fuse(config_.method, estimates_, context, fused_);
    std::copy_n(fused.position.begin(), d, xi.begin());
    fusion::diagonal(fused, num_dims_, vi);
  }
}

}  // namespace csipos::model
