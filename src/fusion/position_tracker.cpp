// SPDX-License-Identifier: MIT
#include "csipos/fusion/position_tracker.h"

#include "csipos/core/check.h"
#include "csipos/core/error.h"

#include <Eigen/Dense>

#include <algorithm>

namespace csipos::fusion {

namespace {
// At most 6 x 6 (3-D position and velocity): on the stack, no allocation per fix.
using matrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor, 6, 6>;
using vector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1>;
using matrix_view = Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;
using const_matrix_view = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;
using vector_view = Eigen::Map<Eigen::VectorXd>;
using const_vector_view = Eigen::Map<const Eigen::VectorXd>;
}  // namespace

void validate(const tracker_config& config) {
  field_validator v("tracker_config");
  visit_fields(v, config);
}

position_tracker::position_tracker(const tracker_config& config, int num_dims) : config_(config), dims_(num_dims) {
  validate(config);
  if (num_dims != 2 && num_dims != 3) raise("position_tracker: {} dimensions; must be 2 or 3", num_dims);
}

track_step position_tracker::update(double time_s, std::span<const double> z, std::span<const double> r,
                                    std::span<double> position, std::span<double> covariance) {
  const int d = dims_, n = 2 * d;
  const auto du = static_cast<std::size_t>(d);
  CSIPOS_CHECK(z.size() == du && r.size() == du * du && position.size() == du && covariance.size() == du * du);
  if (started_ && time_s < time_s_) {
    // Passed through unchanged (the outputs may be the inputs).
    if (position.data() != z.data()) std::copy(z.begin(), z.end(), position.begin());
    if (covariance.data() != r.data()) std::copy(r.begin(), r.end(), covariance.begin());
    return track_step::out_of_order;
  }
  matrix_view p(p_.data(), n, n);
  vector_view s(s_.data(), n);
  // A copy: position and covariance may be z's and r's memory, written below.
  const matrix fix_r = const_matrix_view(r.data(), d, d);
  const vector fix_z = const_vector_view(z.data(), d);
  const double dt = time_s - time_s_;
  const bool restart = !started_ || dt > config_.max_gap_s;
  if (restart) {
    // The fix is the position; the velocity is unknown within its prior.
    s.setZero();
    s.head(d) = fix_z;
    p.setZero();
    p.topLeftCorner(d, d) = fix_r;
    p.bottomRightCorner(d, d).diagonal().setConstant(config_.initial_speed_sd_m_s * config_.initial_speed_sd_m_s);
    started_ = true;
  } else {
    matrix f = matrix::Identity(n, n);
    f.topRightCorner(d, d).diagonal().setConstant(dt);
    const double q = config_.acceleration_psd_m2_s3;
    matrix qm = matrix::Zero(n, n);
    qm.topLeftCorner(d, d).diagonal().setConstant(q * dt * dt * dt / 3.0);
    qm.topRightCorner(d, d).diagonal().setConstant(q * dt * dt / 2.0);
    qm.bottomLeftCorner(d, d).diagonal().setConstant(q * dt * dt / 2.0);
    qm.bottomRightCorner(d, d).diagonal().setConstant(q * dt);
    s = f * s;
    p = f * p * f.transpose() + qm;
    // Update, H = [I 0]: H P H^T is P's top-left block, P H^T its left columns.
    const matrix innovation_cov = p.topLeftCorner(d, d) + fix_r;
    const matrix k = innovation_cov.ldlt().solve(p.leftCols(d).transpose()).transpose();  // [n, d]
    s += k * (fix_z - s.head(d));
    matrix ikh = matrix::Identity(n, n);
    ikh.leftCols(d) -= k;
    p = ikh * p * ikh.transpose() + k * fix_r * k.transpose();  // Joseph form: stays symmetric PSD
  }
  time_s_ = time_s;
  vector_view(position.data(), d) = s.head(d);
  matrix_view(covariance.data(), d, d) = p.topLeftCorner(d, d);
  return restart ? track_step::started : track_step::continued;
}

}  // namespace csipos::fusion
