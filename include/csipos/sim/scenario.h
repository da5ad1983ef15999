// SPDX-License-Identifier: MIT
// A simulated measurement campaign: the room and what is in it, the APs, the robot-borne UE,
// impairments, and the robot's training and test paths. Presets reproduce the paper's four
// scenarios (section V-B); any scenario can be written to and read from JSON
// (docs/simulator.md documents every field).
#pragma once

#include "csipos/core/ofdm_numerology.h"
#include "csipos/sim/blocker.h"
#include "csipos/sim/clusters.h"
#include "csipos/core/vec3.h"
#include "csipos/sim/impairments.h"
#include "csipos/sim/room.h"
#include "csipos/sim/trajectory.h"

#include <string>
#include <string_view>
#include <vector>

namespace csipos::sim {

/// An access point with a uniform linear array.
struct ap_config {
  std::string name = "AP1";
  /// Array centre [m], inside the room.
  vec3 position_m{0.3, 1.0, 1.2};
  /// Direction of the array axis, counter-clockwise from +x in the horizontal plane [rad].
  double array_azimuth_rad = 1.5707963267948966;
  /// Elevation of the array axis above the horizontal plane [rad], in [-pi/2, pi/2]; 0 is a
  /// horizontal array (azimuth only), pi/2 a vertical one (elevation only).
  double array_tilt_rad = 0.0;
  /// Receive antennas MR, in [1, 16].
  int num_rx = 4;
  /// Element spacing [m]; 0 means half a wavelength at the carrier.
  double antenna_spacing_m = 0.0;
};

/// The robot-borne UE: num_tx antennas on a line across the direction of travel.
struct ue_config {
  /// Transmit antennas MT, in [1, 8].
  int num_tx = 2;
  /// Spacing between UE antennas [m], > 0.
  double antenna_spacing_m = 0.05;
  /// Antenna height above the floor [m], > 0.
  double height_m = 0.25;
  /// true: the array turns with the robot (across its heading); false: it keeps the fixed
  /// yaw below whatever the robot does (a UE on a stabilised turret, or a simulation that
  /// wants the heading effect out).
  bool turns_with_robot = true;
  /// Direction of the array's normal when it does not turn, counter-clockwise from +x [rad].
  double fixed_yaw_rad = 0.0;
};

/// A fixed point scatterer (furniture, appliances): single-bounce bistatic scattering with
/// amplitude lambda sqrt(rcs) / ((4 pi)^1.5 d1 d2).
struct point_scatterer {
  vec3 position_m;
  /// Radar cross-section [m^2], > 0.
  double rcs_m2 = 0.5;
  /// Phase of the scattering coefficient [rad].
  double phase_rad = 0.0;
};

/// People walking through the room: each is a cylinder that blocks paths and a point scatterer
/// at chest height, moving on its own random walk over the whole room.
struct people_config {
  /// How many, in [0, 16].
  int count = 0;
  double speed_m_per_s = 0.8;
  double radius_m = 0.2;
  double height_m = 1.7;
  double attenuation_db = 12.0;
  double rcs_m2 = 1.0;
};

/// The OFDM numerology the APs measure: VHT (802.11ac, 312.5 kHz, W = 64 ... 512) or HE-SU
/// (802.11ax, 78.125 kHz, W = 256 ... 2048: core/ofdm_numerology.h).
enum class ofdm_format { vht, he };
const char* to_string(ofdm_format f);
/// "vht" or "he"; throws csipos::error naming the valid ones.
ofdm_format ofdm_format_from_string(const std::string& name);

/// Everything the simulator needs.
struct scenario {
  std::string name = "custom";
  std::string description;
  sim::room room;
  /// Carrier [Hz], bandwidth [Hz] (20, 40, 80 or 160 MHz) and the numerology at it.
  double carrier_hz = 5.21e9;
  double bandwidth_hz = 80e6;
  ofdm_format format = ofdm_format::vht;
  /// Where the robot drives; the positioning target area.
  area_rect area{1.0, 1.0, 3.0, 4.0};
  std::vector<ap_config> aps{ap_config{}};
  ue_config ue;
  std::vector<point_scatterer> scatterers;
  std::vector<panel_blocker> blockers;
  people_config people;
  /// Highest reflection order of the image-source model, in [0, 6].
  int max_reflection_order = 3;
  /// The diffuse cluster component (3GPP TR 38.901 large-scale parameters), one draw per AP.
  cluster_config clusters;
  impairment_config impairments;
  trajectory_config train_trajectory;
  trajectory_config test_trajectory{.kind = trajectory_kind::vip};
  /// Default sample counts of `csipos simulate`, >= 1.
  int default_num_train = 16000;
  int default_num_test = 2000;
};

/// The largest room side validate() accepts [m].
inline constexpr double max_room_side_m = 1000.0;

/// Checks a scenario; throws csipos::error naming the field, e.g.
/// "scenario.aps[1].position_m = (7, 1, 1) lies outside the 6 x 7 x 3 m room".
void validate(const scenario& s);

/// The scenario's OFDM numerology (its format at its bandwidth and carrier).
ofdm_numerology numerology_of(const scenario& s);

/// Names of the built-in presets: lab-los, livingroom-nlos, kitchen-nlos, livingroom-multipoint.
std::vector<std::string> preset_names();
/// A built-in preset; throws csipos::error listing the valid names for an unknown one.
scenario preset(std::string_view name);

/// The scenario as pretty-printed JSON (every field, so it doubles as a template).
std::string to_json(const scenario& s);
/// Parses JSON. Fields left out keep the defaults of `base`, so a file can start from a preset
/// ("preset": "lab-los") and change a few fields. Unknown fields are errors (a typo must not be
/// silently ignored). `origin` names the source in messages.
scenario scenario_from_json(std::string_view json_text, std::string_view origin);

}  // namespace csipos::sim
