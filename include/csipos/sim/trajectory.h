// SPDX-License-Identifier: MIT
// Robot trajectories: where the UE is, and which way it faces, at each packet. Training paths
// cover the area densely; test paths follow the paper's shapes ("VIP" letters, a rectangle) or
// are a random hold-out of a training-like path.
#pragma once

#include "csipos/core/rng.h"

#include <span>
#include <string>
#include <vector>

namespace csipos::sim {

/// Axis-aligned target area on the floor [m].
struct area_rect {
  double x_min = 0.0, y_min = 0.0, x_max = 1.0, y_max = 1.0;
  double width() const { return x_max - x_min; }
  double depth() const { return y_max - y_min; }
};

/// The robot at one packet.
struct pose {
  /// Position of the robot centre on the floor [m].
  double x_m = 0.0, y_m = 0.0;
  /// Direction of travel, counter-clockwise from +x [rad].
  double heading_rad = 0.0;
  /// Time of the packet since the campaign started [s].
  double time_s = 0.0;
};

/// A 2-D waypoint [m].
struct point2 {
  double x = 0.0, y = 0.0;
};

/// Shapes of robot path.
enum class trajectory_kind {
  /// Straight legs of random length and direction, reflected at the area's border: the
  /// stationary distribution is uniform, so long runs cover the area evenly (training).
  random_walk,
  /// The letters V, I, P drawn through the area (the paper's test path, scenarios a, b).
  vip,
  /// A rectangle inset in the area (scenario d's test path).
  rectangle,
  /// A random walk of train + test packets; test rows are a random 20 % of it (scenario c).
  holdout,
  /// Independent positions drawn uniformly over the area, each with a uniformly random
  /// heading: no path at all (a random survey; the usual benchmark of channel-model papers).
  uniform,
};

/// "random-walk", "vip", "rectangle", "holdout", "uniform".
std::string to_string(trajectory_kind kind);
/// Inverse of to_string; throws csipos::error for an unknown name.
trajectory_kind trajectory_kind_from_string(const std::string& name);

/// How the robot drives.
struct trajectory_config {
  trajectory_kind kind = trajectory_kind::random_walk;
  /// Driving speed [m/s], > 0.
  double speed_m_per_s = 0.25;
  /// Packets per second, > 0. Speed / rate is the spacing between samples: 2.5 cm by default,
  /// so the default 16,000 training rows trace 400 m of path and cover a 3 x 4.5 m area with
  /// lines ~3 cm apart (at 1 cm spacing they would cover it three times more sparsely).
  double packet_rate_hz = 10.0;
  /// Turning speed when the robot turns in place at a corner [rad/s], > 0; packets keep
  /// coming while it turns (same position, new heading).
  double turn_rate_rad_per_s = 1.5;
  /// Mean leg length of the random walk [m], > 0 (exponentially distributed).
  double mean_leg_m = 0.8;
  /// Inset of vip / rectangle shapes from the area's border [m], >= 0.
  double inset_m = 0.2;
};

/// Checks ranges; throws csipos::error naming the field.
void validate(const trajectory_config& config, const area_rect& area);

/// `num_samples` packets of a random walk in `area`, starting at a random point.
std::vector<pose> random_walk_trajectory(const area_rect& area, std::size_t num_samples,
                                         const trajectory_config& config, rng& engine);

/// `num_samples` independent uniformly random poses in `area` (heading uniform in [-pi, pi)),
/// one packet period apart in time.
std::vector<pose> uniform_trajectory(const area_rect& area, std::size_t num_samples,
                                     const trajectory_config& config, rng& engine);

/// `num_samples` packets evenly spaced along the polyline `waypoints` (heading = direction of
/// the current leg; the robot does not stop at corners).
std::vector<pose> polyline_trajectory(std::span<const point2> waypoints, std::size_t num_samples,
                                      const trajectory_config& config);

/// The letters V, I, P as one drivable polyline filling `area` inset by `inset_m`.
std::vector<point2> vip_waypoints(const area_rect& area, double inset_m);
/// A closed rectangle inset by `inset_m`.
std::vector<point2> rectangle_waypoints(const area_rect& area, double inset_m);

/// Picks round(fraction * n) distinct indices of [0, n) at random, ascending.
std::vector<std::size_t> random_holdout(std::size_t n, double fraction, rng& engine);

}  // namespace csipos::sim
