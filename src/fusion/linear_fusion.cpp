// SPDX-License-Identifier: MIT
#include "csipos/fusion/linear_fusion.h"

#include "csipos/core/check.h"
#include "csipos/core/error.h"
#include "csipos/core/rng.h"

#include <cmath>
#include <numeric>

namespace csipos::fusion {

void validate(const linear_fusion_config& c) {
  if (c.epochs < 1) raise("linear_fusion_config::epochs = {}; must be >= 1", c.epochs);
  if (c.batch_size < 1) raise("linear_fusion_config::batch_size = {}; must be >= 1", c.batch_size);
  if (!(c.learning_rate > 0.0)) raise("linear_fusion_config::learning_rate = {}; must be > 0", c.learning_rate);
  if (!(c.validation_fraction >= 0.0 && c.validation_fraction < 0.5)) {
    raise("linear_fusion_config::validation_fraction = {}; must be in [0, 0.5)", c.validation_fraction);
  }
}

linear_fusion linear_fusion::averaging(std::span<const double> grid_points_kd, int num_dims,
                                       std::size_t num_maps) {
  const auto d = static_cast<std::size_t>(num_dims);
  CSIPOS_CHECK(d >= 1 && num_maps >= 1 && !grid_points_kd.empty() && grid_points_kd.size() % d == 0);
  linear_fusion f;
  f.num_maps_ = num_maps;
  f.num_grid_points_ = grid_points_kd.size() / d;
  f.num_dims_ = num_dims;
  const std::size_t cols = num_maps * f.num_grid_points_;
  f.weights_.assign(d * cols, 0.0);
  for (std::size_t j = 0; j < d; ++j) {
    for (std::size_t b = 0; b < num_maps; ++b) {
      for (std::size_t k = 0; k < f.num_grid_points_; ++k) {
        f.weights_[j * cols + b * f.num_grid_points_ + k] = grid_points_kd[k * d + j] / static_cast<double>(num_maps);
      }
    }
  }
  return f;
}

linear_fusion linear_fusion::from_weights(std::vector<double> weights, int num_dims, std::size_t num_maps,
                                         std::size_t num_grid_points) {
  if (num_dims < 1 || num_maps < 1 || num_grid_points < 1) {
    raise("nn fusion weights: D = {}, B' = {}, K = {}; each must be >= 1", num_dims, num_maps, num_grid_points);
  }
  if (weights.size() != static_cast<std::size_t>(num_dims) * num_maps * num_grid_points) {
    raise("nn fusion weights: {} values for D = {}, B' = {}, K = {} (D B' K = {})", weights.size(), num_dims, num_maps,
          num_grid_points, static_cast<std::size_t>(num_dims) * num_maps * num_grid_points);
  }
  for (std::size_t i = 0; i < weights.size(); ++i) {
    if (!std::isfinite(weights[i])) raise("nn fusion weights: value {} is {}", i, weights[i]);
  }
  linear_fusion f;
  f.num_maps_ = num_maps;
  f.num_grid_points_ = num_grid_points;
  f.num_dims_ = num_dims;
  f.weights_ = std::move(weights);
  return f;
}

void linear_fusion::apply(std::span<const float> stacked_maps, std::span<double> x_hat_d) const {
  const std::size_t cols = num_maps_ * num_grid_points_;
  CSIPOS_CHECK(stacked_maps.size() == cols && x_hat_d.size() == static_cast<std::size_t>(num_dims_));
  for (std::size_t j = 0; j < x_hat_d.size(); ++j) {
    const double* w = weights_.data() + j * cols;
    double s = 0.0;
    for (std::size_t c = 0; c < cols; ++c) s += w[c] * stacked_maps[c];
    x_hat_d[j] = s;
  }
}

linear_fusion_report linear_fusion::train(std::span<const float> stacked_maps,
                                          std::span<const double> positions, std::size_t num_rows,
                                          const linear_fusion_config& config) {
  validate(config);
  const std::size_t cols = num_maps_ * num_grid_points_, d = static_cast<std::size_t>(num_dims_);
  CSIPOS_CHECK(stacked_maps.size() == num_rows * cols && positions.size() == num_rows * d);
  if (num_rows == 0) raise("nn fusion: no training rows");
  // A seeded split: the first num_val rows of a shuffle are held out.
  std::vector<std::size_t> rows(num_rows);
  std::iota(rows.begin(), rows.end(), std::size_t{0});
  rng split(derive_seed(config.seed, 7));
  for (std::size_t i = num_rows; i > 1; --i) std::swap(rows[i - 1], rows[split.uniform_index(i)]);
  const auto num_val = static_cast<std::size_t>(std::llround(config.validation_fraction * static_cast<double>(num_rows)));
  const std::span<const std::size_t> held_out(rows.data(), num_val), order_rows(rows.data() + num_val, num_rows - num_val);
  if (order_rows.empty()) raise("nn fusion: no training rows left after holding out {}", num_val);
  std::vector<double> x_hat(d);
  const auto mde = [&](std::span<const std::size_t> which) {
    double s = 0.0;
    for (const auto row : which) {
      apply(stacked_maps.subspan(row * cols, cols), x_hat);
      double norm2 = 0.0;
      for (std::size_t j = 0; j < d; ++j) norm2 += (x_hat[j] - positions[row * d + j]) * (x_hat[j] - positions[row * d + j]);
      s += std::sqrt(norm2);
    }
    return which.empty() ? 0.0 : s / static_cast<double>(which.size());
  };
  linear_fusion_report report;
  report.num_train = order_rows.size();
  report.num_validation = num_val;
  report.train_mde.push_back(mde(order_rows));
  report.validation_mde.push_back(mde(held_out));
  std::vector<double> best = weights_;
  double best_val = report.validation_mde.back();
  // Adam (Kingma & Ba) with the usual constants; the loss is convex in the weights, so plain
  // mini-batch Adam from the averaging start converges without a schedule.
  constexpr double beta1 = 0.9, beta2 = 0.999, eps = 1e-8;
  std::vector<double> m(weights_.size(), 0.0), v(weights_.size(), 0.0), grad(weights_.size());
  std::vector<std::size_t> order(order_rows.begin(), order_rows.end());
  rng r(config.seed);
  std::int64_t step = 0;
  const auto batch = static_cast<std::size_t>(config.batch_size);
  const std::size_t n = order.size();
  for (int epoch = 1; epoch <= config.epochs; ++epoch) {
    for (std::size_t i = n; i > 1; --i) std::swap(order[i - 1], order[r.uniform_index(i)]);
    double loss_sum = 0.0;
    for (std::size_t start = 0; start < n; start += batch) {
      const std::size_t stop = std::min(n, start + batch);
      std::fill(grad.begin(), grad.end(), 0.0);
      for (std::size_t s = start; s < stop; ++s) {
        const std::size_t row = order[s];
        const auto p = stacked_maps.subspan(row * cols, cols);
        apply(p, x_hat);
        double norm2 = 0.0;
        for (std::size_t j = 0; j < d; ++j) {
          x_hat[j] -= positions[row * d + j];
          norm2 += x_hat[j] * x_hat[j];
        }
        const double norm = std::sqrt(norm2);
        loss_sum += norm;
        if (norm < 1e-12) continue;  // |e| is not differentiable at 0; its subgradient 0 is fine
        for (std::size_t j = 0; j < d; ++j) {
          const double g = x_hat[j] / norm;
          double* gj = grad.data() + j * cols;
          for (std::size_t c = 0; c < cols; ++c) gj[c] += g * p[c];
        }
      }
      ++step;
      const double inv_n = 1.0 / static_cast<double>(stop - start);
      const double c1 = 1.0 - std::pow(beta1, static_cast<double>(step));
      const double c2 = 1.0 - std::pow(beta2, static_cast<double>(step));
      for (std::size_t i = 0; i < weights_.size(); ++i) {
        const double g = grad[i] * inv_n;
        m[i] = beta1 * m[i] + (1 - beta1) * g;
        v[i] = beta2 * v[i] + (1 - beta2) * g * g;
        weights_[i] -= config.learning_rate * (m[i] / c1) / (std::sqrt(v[i] / c2) + eps);
      }
    }
    report.train_mde.push_back(loss_sum / static_cast<double>(n));
    report.validation_mde.push_back(mde(held_out));
    // Without a hold-out every epoch "improves": the last one stays.
    if (num_val == 0 || report.validation_mde.back() < best_val) {
      best_val = report.validation_mde.back();
      best = weights_;
      report.best_epoch = epoch;
    }
  }
  weights_ = std::move(best);
  const auto scored = num_val == 0 ? order_rows : held_out;
  report.residual_covariance.assign(d * d, 0.0);
  for (const auto row : scored) {
    apply(stacked_maps.subspan(row * cols, cols), x_hat);
    for (std::size_t j = 0; j < d; ++j) x_hat[j] -= positions[row * d + j];
    for (std::size_t j = 0; j < d; ++j) {
      for (std::size_t k = 0; k < d; ++k) report.residual_covariance[j * d + k] += x_hat[j] * x_hat[k] / static_cast<double>(scored.size());
    }
  }
  return report;
}

}  // namespace csipos::fusion
