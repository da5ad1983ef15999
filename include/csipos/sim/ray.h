// SPDX-License-Identifier: MIT
// The simulator's intermediate product between geometry and frequency response: propagation
// paths with their exact length and amplitude for every (receive, transmit) antenna pair.
// Stored as structure of arrays so a sample's rays live in a few reusable buffers.
#pragma once

#include "csipos/core/check.h"
#include "csipos/core/vec3.h"

#include <cstddef>
#include <span>
#include <vector>

namespace csipos::sim {

/// How a ray reached the receiver.
enum class ray_kind {
  direct,
  /// Specular reflections off the room's surfaces (image sources).
  reflected,
  /// Single bounce off a point scatterer (furniture, a person).
  scattered,
  /// A ray of the diffuse cluster component (clusters.h).
  clustered,
};

/// Rays of one link; per-pair values in row-major [num_rays, num_rx, num_tx] order.
class ray_set {
 public:
  explicit ray_set(std::size_t num_pairs = 1) : num_pairs_(num_pairs) {}

  /// Empties the set and sets the number of antenna pairs (capacity is kept).
  void reset(std::size_t num_pairs) {
    num_pairs_ = num_pairs;
    kind_.clear();
    order_.clear();
    phase_rad_.clear();
    arrival_point_m_.clear();
    length_m_.clear();
    amplitude_.clear();
  }

  /// Appends a ray; returns its index. Fill its per-pair values through length_m(i) and
  /// amplitude(i).
  /// `arrival_point_m` is the point the ray reaches the AP from (its last interaction, or the
  /// UE for the direct ray): the arrival direction for angle statistics.
  std::size_t add(ray_kind kind, int order, double phase_rad, const vec3& arrival_point_m) {
    kind_.push_back(kind);
    order_.push_back(order);
    phase_rad_.push_back(phase_rad);
    arrival_point_m_.push_back(arrival_point_m);
    length_m_.resize(length_m_.size() + num_pairs_);
    amplitude_.resize(amplitude_.size() + num_pairs_);
    return kind_.size() - 1;
  }

  std::size_t size() const { return kind_.size(); }
  std::size_t num_pairs() const { return num_pairs_; }
  ray_kind kind(std::size_t i) const { return kind_[i]; }
  /// Number of specular reflections (0 for direct and single-bounce scattered rays).
  int order(std::size_t i) const { return order_[i]; }
  /// Extra phase of the interaction (a scatterer's phase) [rad].
  double phase_rad(std::size_t i) const { return phase_rad_[i]; }
  /// Last interaction point before the AP [m] (see add).
  const vec3& arrival_point_m(std::size_t i) const { return arrival_point_m_[i]; }
  /// Path length per antenna pair [m].
  std::span<double> length_m(std::size_t i) { return {length_m_.data() + i * num_pairs_, num_pairs_}; }
  std::span<const double> length_m(std::size_t i) const {
    return {length_m_.data() + i * num_pairs_, num_pairs_};
  }
  /// Real amplitude per antenna pair: free-space loss x reflection coefficients x blockage.
  std::span<double> amplitude(std::size_t i) { return {amplitude_.data() + i * num_pairs_, num_pairs_}; }
  std::span<const double> amplitude(std::size_t i) const {
    return {amplitude_.data() + i * num_pairs_, num_pairs_};
  }

 private:
  std::size_t num_pairs_;
  std::vector<ray_kind> kind_;
  std::vector<int> order_;
  std::vector<double> phase_rad_;
  std::vector<vec3> arrival_point_m_;
  std::vector<double> length_m_;
  std::vector<double> amplitude_;
};

}  // namespace csipos::sim
