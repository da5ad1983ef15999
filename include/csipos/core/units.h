// SPDX-License-Identifier: MIT
// Physical constants and the only unit conversions in csipos. Inside the library everything is
// SI (metres, seconds, hertz, radians) and power is linear; dB appears only at the edges.
#pragma once

#include <cmath>
#include <numbers>

namespace csipos {

/// Speed of light in vacuum [m/s].
inline constexpr double speed_of_light_m_per_s = 299'792'458.0;
/// 2*pi.
inline constexpr double two_pi = 2.0 * std::numbers::pi;

/// Power ratio from decibels: 10^(db/10).
inline double db_to_power(double db) { return std::pow(10.0, db / 10.0); }
/// Amplitude ratio from decibels: 10^(db/20).
inline double db_to_amplitude(double db) { return std::pow(10.0, db / 20.0); }
/// Decibels from a linear power ratio.
inline double power_to_db(double power) { return 10.0 * std::log10(power); }

/// The largest coordinate a position may have [m], in a dataset, a report or a fusion's input:
/// projected map frames (UTM) reach 10^7 m; a larger value is a unit or parsing error, and its
/// square (a variance, a fusion's weights) can overflow to infinity.
inline constexpr double max_position_m = 1e7;

/// The least variance any estimate is taken to have [m^2], (1 mm)^2: a map concentrated on one
/// grid point has variance 0, which would claim certainty (and weigh 1/0). Far below any map's
/// real uncertainty, so it only guards that case. Gaussian conflation, the tracker and the
/// covariance calibration all floor at it.
inline constexpr double min_variance_m2 = 1e-6;

/// Wavelength [m] of a carrier [Hz].
inline double wavelength_m(double frequency_hz) { return speed_of_light_m_per_s / frequency_hz; }

}  // namespace csipos
