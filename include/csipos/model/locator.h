// SPDX-License-Identifier: MIT
// Deployed positioning, end to end: CSI of every AP for a sample -> each network's features ->
// each network (the Torch-free folded form, nn/dense_network.h) -> fusion -> position and
// per-axis variance. What a central processor runs; benchmarked against a NumPy + PyTorch peer
// in bench/bench_locate.cpp.
#pragma once

#include "csipos/fusion/fuse.h"
#include "csipos/model/inference_model.h"
#include "csipos/nn/dense_network.h"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace csipos::model {

struct locator_config {
  /// How the maps of several networks combine (ignored for a single network).
  fusion::method method = fusion::method::gaussian_conflation;
  fusion::conflation_config conflation;
  /// Inference weights: f16 halves the memory traffic of batch-1 inference (dense_network.h).
  nn::weight_precision precision = nn::weight_precision::f32;
  /// Threads for features and networks, >= 1.
  int threads = 2;
  /// Each network's covariance as calibrated (its checkpoint's calibration) or as its map states it.
  stated_covariance covariance = stated_covariance::calibrated;
};

class locator {
 public:
  /// Networks trained on data shaped like `header` (checked); probability-map models must share
  /// one grid when fused. `nn` holds trained NN-fusion weights for method nn_fusion, and
  /// nn_covariance [D, D] their error covariance on held-out rows (the fixes' covariance, which
  /// the linear layer itself does not give: without it NN fusion's variance is 0).
  locator(std::vector<inference_model> models, const io::dataset_header& header, const locator_config& config,
          std::optional<fusion::linear_fusion> nn = std::nullopt, std::vector<double> nn_covariance = {});
  /// The same with models shared with their owner (the Python module's csipos.Model objects):
  /// the locator only reads them.
  locator(std::vector<std::shared_ptr<const inference_model>> models, const io::dataset_header& header,
          const locator_config& config, std::optional<fusion::linear_fusion> nn = std::nullopt,
          std::vector<double> nn_covariance = {});
  ~locator();

  std::size_t num_networks() const { return nets_.size(); }

  /// Positions x [n, D] and per-axis variances [n, D] for the n rows of `chunk` (every AP's
  /// CSI). Rows some network cannot use (an AP did not hear the packet, zero CSI) get NaN.
  /// Not const: it reuses its buffers, so one thread at a time calls it (it runs its own
  /// threads inside, config.threads).
  void locate(const io::dataset_chunk& chunk, std::span<double> x, std::span<double> variance);

  /// What each network concluded about each row of `chunk`, before fusion: the live agent's
  /// report (live/report_message.h). Means [n, B, D] and covariance matrices [n, B, D, D]
  /// (Eqs. expectedlocation, covariancematrix; a coordinate network's covariance is 0), rows
  /// some network cannot use marked in `usable` [n]; with `with_maps` the maps [n, B, K] too
  /// (every network a probability map on one grid; throws otherwise).
  struct estimates {
    std::vector<double> means, covariances;
    std::vector<std::uint8_t> usable;
    std::vector<float> maps;
  };
  void estimate(const io::dataset_chunk& chunk, estimates& out, bool with_maps);

 private:
  /// Features and every network's forward pass on `chunk` (into each slot's out and keep).
  void run_networks(const io::dataset_chunk& chunk);
  /// The constructors' common part: network b runs dense[b], made from models[b].
  void init(std::vector<std::shared_ptr<const inference_model>> models, std::vector<nn::dense_network> dense,
            const io::dataset_header& header);

  struct network_slot;
  struct shared_features;
  std::vector<std::unique_ptr<network_slot>> nets_;
  std::vector<std::unique_ptr<shared_features>> shared_;
  // Per-sample fusion buffers, reused across calls.
  std::vector<fusion::estimate> estimates_;
  std::vector<float> maps_, fused_;
  locator_config config_;
  std::optional<fusion::linear_fusion> nn_;
  std::vector<double> nn_covariance_;
  int num_dims_ = 2;
};

}  // namespace csipos::model
