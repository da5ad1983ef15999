// SPDX-License-Identifier: MIT
// NN-based probability fusion, section IV-C: a bias-free linear layer on the stacked maps,
//   x_hat = G_bar p_bar,  p_bar = [p[1]; ...; p[B']]  [B' K],  G_bar [D, B' K],
// initialised to (1/B') [G, ..., G] (so before training it is averaging, exactly) and trained
// with the mean-distance-error loss L = (1/U) sum_u |x_u - x_hat_u|, Eq. (MDE), the per-map
// networks frozen. With the maps fixed this is a convex problem in G_bar; it is solved here by
// mini-batch Adam with the analytic gradient dL/dG_bar = (1/U) sum_u e_u / |e_u| p_bar_u^T,
// e_u = x_hat_u - x_u, so the fusion stage needs no Torch. The maps it learns from are the
// networks' maps on their own training rows, sharper than on new data; a held-out share of those
// rows picks the epoch to keep, and averaging itself is a candidate, so it never ends worse than
// averaging there.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace csipos::fusion {

struct linear_fusion_config {
  /// Passes over the training rows, >= 1.
  int epochs = 40;
  /// Rows per Adam step, >= 1.
  int batch_size = 256;
  /// Adam step size [m per unit probability], > 0.
  double learning_rate = 1e-3;
  /// Share of the rows held out, in [0, 0.5): after every epoch the weights are scored on them
  /// and the best epoch's are kept, the averaging start (epoch 0) included, so the result is
  /// never worse than averaging on the held-out rows. 0: all rows train, the last epoch stays.
  double validation_fraction = 0.1;
  /// Seed of the shuffling and of the hold-out split.
  std::uint64_t seed = 1;
};

/// What a training run did: the MDE [m] on the training rows (index 0: the averaging start;
/// then each epoch's running mean while the weights move) and on the held-out rows after each
/// epoch (exact; empty rows give 0), and the epoch whose weights were kept (0: averaging).
/// residual_covariance [D, D] is E[e e^T] of the kept weights' errors e = x_hat - x on the
/// held-out rows (the training rows when none are held out): the uncertainty of a fix, which
/// the linear layer itself does not give and a tracker needs (docs/deploy.md).
struct linear_fusion_report {
  std::vector<double> train_mde, validation_mde;
  int best_epoch = 0;
  std::size_t num_train = 0, num_validation = 0;
  std::vector<double> residual_covariance;
};

void validate(const linear_fusion_config& config);

class linear_fusion {
 public:
  /// (1/B') [G, ..., G] for grid points G [K, D] (row-major) and B' = num_maps.
  static linear_fusion averaging(std::span<const double> grid_points_kd, int num_dims,
                                 std::size_t num_maps);

  /// Trained weights G_bar [D, B' K] back (io/fusion_weights_file.h); throws csipos::error
  /// when their size is not D B' K or one is not finite.
  static linear_fusion from_weights(std::vector<double> weights, int num_dims, std::size_t num_maps,
                                    std::size_t num_grid_points);

  std::size_t num_maps() const { return num_maps_; }
  std::size_t num_grid_points() const { return num_grid_points_; }
  int num_dims() const { return num_dims_; }
  /// G_bar [D, B' K], row-major.
  std::span<const double> weights() const { return weights_; }

  /// x_hat [D] from one sample's stacked maps [B' K].
  void apply(std::span<const float> stacked_maps, std::span<double> x_hat_d) const;

  /// Minimises the MDE over rows of stacked maps [N, B' K] and positions [N, D] (less the
  /// held-out share, see linear_fusion_config).
  linear_fusion_report train(std::span<const float> stacked_maps, std::span<const double> positions,
                             std::size_t num_rows, const linear_fusion_config& config);

 private:
  std::size_t num_maps_ = 0, num_grid_points_ = 0;
  int num_dims_ = 2;
  std::vector<double> weights_;
};

}  // namespace csipos::fusion
