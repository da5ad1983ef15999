// SPDX-License-Identifier: MIT
// Tracking a device over consecutive fused positions (beyond the paper): a Kalman
// filter with the constant-velocity motion model, on the Gaussian moments the fusion gives.
//
// State s = [p; v] (position and velocity, D each). Between two fixes dt seconds apart the
// velocity takes a random walk driven by white acceleration noise of spectral density q
// [m^2/s^3] per axis (the "continuous white noise acceleration" model):
//   s' = F s,  F = [I, dt I; 0, I],
//   Q  = q [dt^3/3 I, dt^2/2 I; dt^2/2 I, dt I].
// A fix z (the fused position) with covariance R (the fused covariance) updates it:
//   K = P H^T (H P H^T + R)^-1,  s = s + K (z - H s),  P = (I - K H) P (Joseph form),  H = [I 0].
// q sets how fast the device may change its velocity: 0 is a device that never accelerates,
// (0.5 m/s^2)^2 x 1 s ~ 0.25 a walking person, larger a robot that stops and turns.
#pragma once

#include "csipos/core/fields.h"

#include <array>
#include <cstdint>
#include <span>
#include <type_traits>

namespace csipos::fusion {

struct tracker_config {
  /// Acceleration noise spectral density q [m^2/s^3] per axis, >= 0.
  double acceleration_psd_m2_s3 = 0.25;
  /// Standard deviation of the velocity before the first fix has shown any [m/s], >= 0.
  double initial_speed_sd_m_s = 1.0;
  /// A gap longer than this [s] restarts the track, > 0.
  double max_gap_s = 2.0;

  bool operator==(const tracker_config&) const = default;
};

template <typename Visitor, typename Config>
  requires std::is_same_v<std::remove_const_t<Config>, tracker_config>
void visit_fields(Visitor& v, Config& c) {
  v.field("acceleration_psd_m2_s3", c.acceleration_psd_m2_s3,
          {.flag = "--track-q", .help = "tracker: acceleration noise spectral density [m^2/s^3]", .min = 0.0});
  v.field("initial_speed_sd_m_s", c.initial_speed_sd_m_s,
          {.flag = "--track-initial-speed", .help = "tracker: velocity standard deviation before the first fix [m/s]", .min = 0.0});
  v.field("max_gap_s", c.max_gap_s,
          {.flag = "--track-max-gap", .help = "tracker: a longer gap between fixes restarts the track [s]", .min = 0.0,
           .min_open = true});
}

/// Throws csipos::error naming the field ("tracker_config::max_gap_s = 0; must be > 0").
void validate(const tracker_config& config);

/// What a fix did to the track.
enum class track_step {
  /// The track (re)started at this fix: the first one, or after a gap > max_gap_s.
  started,
  /// The fix updated the running track.
  continued,
  /// The fix is older than the track's last one (a packet fused late): the track is left
  /// alone and the fix passed through as it came.
  out_of_order,
};

/// One device's track in D = 2 or 3 dimensions.
class position_tracker {
 public:
  position_tracker(const tracker_config& config, int num_dims);

  /// Takes the fix z [D] with covariance r [D, D] (row-major, symmetric positive semi-definite)
  /// at time_s [s, one clock for the device]; writes the filtered position [D] and its
  /// covariance [D, D] (which may be the same memory as z and r).
  track_step update(double time_s, std::span<const double> z, std::span<const double> r, std::span<double> position,
                    std::span<double> covariance);
  int num_dims() const { return dims_; }

  /// The filtered velocity [D] after the last update [m/s].
  std::span<const double> velocity() const { return {s_.data() + dims_, static_cast<std::size_t>(dims_)}; }
  bool started() const { return started_; }

 private:
  static constexpr int max_state = 6;
  tracker_config config_;
  int dims_ = 2;
  bool started_ = false;
  double time_s_ = 0.0;
  std::array<double, max_state> s_{};
  std::array<double, max_state * max_state> p_{};  // row-major [2D, 2D]
};

}  // namespace csipos::fusion
