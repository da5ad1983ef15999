// SPDX-License-Identifier: MIT
#include "csipos/core/error.h"
#include "csipos/sim/channel_model.h"
#include "csipos/sim/channel_stats.h"
#include "csipos/sim/scenario.h"

#include <gmock/gmock.h>
#include <fmt/format.h>
#include <gtest/gtest.h>

namespace csipos::sim {
namespace {

using testing::HasSubstr;

TEST(scenario, every_preset_is_valid_and_named_as_listed) {
  for (const auto& name : preset_names()) {
    const auto s = preset(name);
    EXPECT_EQ(s.name, name);
    EXPECT_NO_THROW(validate(s)) << name;
  }
  EXPECT_EQ(preset("livingroom-multipoint").aps.size(), 2u);
  EXPECT_THAT([] { preset("garage"); },
              testing::ThrowsMessage<error>(HasSubstr("unknown scenario 'garage'; presets are lab-los")));
}

TEST(scenario, preset_areas_have_the_papers_sizes) {
  const auto a = preset("lab-los").area, b = preset("livingroom-nlos").area,
             c = preset("kitchen-nlos").area;
  EXPECT_NEAR(a.width(), 2.5, 1e-12);
  EXPECT_NEAR(a.depth(), 3.8, 1e-12);
  EXPECT_NEAR(b.width(), 3.0, 1e-12);
  EXPECT_NEAR(b.depth(), 4.5, 1e-12);
  EXPECT_NEAR(c.width(), 1.75, 1e-12);
  EXPECT_NEAR(c.depth(), 2.0, 1e-12);
}

TEST(scenario, json_round_trip_is_exact) {
  for (const auto& name : preset_names()) {
    const auto text = to_json(preset(name));
    EXPECT_EQ(to_json(scenario_from_json(text, "x.json")), text) << name;
  }
}

TEST(scenario, json_starts_from_a_preset_and_overrides_fields) {
  const auto s = scenario_from_json(
      R"({"preset": "kitchen-nlos", "impairments": {"snr_db": 15}, "people": {"count": 3}})",
      "k.json");
  EXPECT_EQ(s.name, "kitchen-nlos");
  EXPECT_EQ(s.impairments.snr_db, 15.0);
  EXPECT_TRUE(s.impairments.timing_offset);
  EXPECT_EQ(s.people.count, 3);
  EXPECT_EQ(s.blockers.size(), preset("kitchen-nlos").blockers.size());
}

TEST(scenario, json_errors_name_the_file_and_the_field) {
  auto expect_error = [](const char* text, const char* message) {
    EXPECT_THAT([&] { scenario_from_json(text, "room.json"); },
                testing::ThrowsMessage<error>(
                    testing::AllOf(HasSubstr("'room.json'"), HasSubstr(message))));
  };
  expect_error(R"({"room": {"size": [1, 2, 3]}})", "scenario.room.size is not a known field");
  expect_error(R"({"people": {"count": "two"}})", "scenario.people.count must be an integer");
  expect_error(R"({"aps": [{"position_m": [1, 2]}]})", "scenario.aps[0].position_m must be a list of 3");
  expect_error(R"({"test_trajectory": {"kind": "zigzag"}})", "unknown trajectory kind 'zigzag'");
  expect_error(R"({"room": )", "invalid JSON");
  expect_error(R"({"room": {"model": "mirror"}})", "scenario.room.model: unknown reflection model 'mirror'; must be fixed or fresnel");
  expect_error(R"({"format": "eht"})", "scenario.format: unknown OFDM format 'eht'; must be vht or he");
  expect_error(R"({"format": 2})", "scenario.format: unknown OFDM format '2'");
}

// The format picks the numerology: HE-SU has 4x the tones of VHT at a quarter of the spacing.
TEST(scenario, the_format_picks_the_numerology) {
  for (const double bw : {20e6, 40e6, 80e6, 160e6}) {
    auto s = scenario_from_json(fmt::format(R"({{"preset": "lab-los", "bandwidth_hz": {}, "format": "he"}})", bw), "he.json");
    const auto he = numerology_of(s);
    s.format = ofdm_format::vht;
    const auto vht = numerology_of(s);
    EXPECT_EQ(he.num_subcarriers, 4 * vht.num_subcarriers);
    EXPECT_DOUBLE_EQ(he.subcarrier_spacing_hz * 4, vht.subcarrier_spacing_hz);
    EXPECT_DOUBLE_EQ(he.num_subcarriers * he.subcarrier_spacing_hz, bw);
  }
  EXPECT_EQ(to_json(scenario_from_json(R"({"preset": "lab-los", "format": "he"})", "he.json")).find("\"format\": \"he\"") != std::string::npos, true);
}

TEST(scenario, validator_names_each_invalid_field) {
  const scenario good = preset("lab-los");
  auto expect_invalid = [](const scenario& s, const char* text) {
    EXPECT_THAT([&] { validate(s); }, testing::ThrowsMessage<error>(HasSubstr(text)));
  };
  auto radio = good;
  radio.carrier_hz = 1e24;  // the phase model's precision: an internal check, before this one
  expect_invalid(radio, "scenario.carrier_hz = 1e+24; must be in [8e+07, 1e11] Hz");
  radio.carrier_hz = 1.0;  // tones below 0 Hz
  expect_invalid(radio, "scenario.carrier_hz = 1; must be in");
  auto named = good;
  named.aps[0].name = "AP 1";
  expect_invalid(named, "scenario.aps[0].name = 'AP 1'; must be 1..64 printable characters");
  auto s = good;
  s.room.size_m.z = 0;
  expect_invalid(s, "scenario.room.size_m");
  s = good;
  s.room.reflection[4] = 1.5;
  expect_invalid(s, "scenario.room.reflection[4]");
  s = good;
  s.bandwidth_hz = 30e6;
  expect_invalid(s, "scenario.bandwidth_hz");
  s = good;
  s.area.x_max = 10;
  expect_invalid(s, "scenario.area");
  s = good;
  s.aps[0].position_m.x = 7;
  expect_invalid(s, "scenario.aps[0].position_m = (7, 3.5, 1) lies outside");
  s = good;
  s.aps[0].num_rx = 0;
  expect_invalid(s, "scenario.aps[0].num_rx");
  s = good;
  s.aps[0].array_tilt_rad = 2.0;
  expect_invalid(s, "scenario.aps[0].array_tilt_rad = 2");
  s = good;
  s.aps.clear();
  expect_invalid(s, "scenario.aps is empty");
  s = good;
  s.ue.num_tx = 9;
  expect_invalid(s, "scenario.ue.num_tx");
  s = good;
  s.ue.height_m = 3.5;
  expect_invalid(s, "scenario.ue.height_m");
  s = good;
  s.scatterers[0].rcs_m2 = 0;
  expect_invalid(s, "scenario.scatterers[0].rcs_m2");
  s = preset("livingroom-nlos");
  s.blockers[0].axis_u = {1, 0, 0};
  s.blockers[0].axis_v = {1, 0, 0};
  expect_invalid(s, "scenario.blockers[0].axis_u / axis_v");
  s = good;
  s.people.count = 20;
  expect_invalid(s, "scenario.people.count");
  s = good;
  s.max_reflection_order = 9;
  expect_invalid(s, "scenario.max_reflection_order");
  s = good;
  s.train_trajectory.kind = trajectory_kind::vip;
  expect_invalid(s, "training paths must be random-walk");
  s = good;
  s.impairments.snr_db = 500;
  expect_invalid(s, "snr_db");
  s = good;
  s.room.permittivity[4] = 0.5;
  expect_invalid(s, "scenario.room.permittivity[4] = 0.5");
  s = good;
  s.clusters.rays_per_cluster = 30;
  expect_invalid(s, "scenario.clusters.rays_per_cluster = 30");
  s = good;
  s.ue.fixed_yaw_rad = std::nan("");
  expect_invalid(s, "scenario.ue.fixed_yaw_rad");
}

TEST(scenario, a_fixed_yaw_ue_array_ignores_the_robot_heading) {
  scenario s = preset("lab-los");
  const pose a{2.0, 3.0, 0.0, 0.0}, b{2.0, 3.0, 1.2, 0.0};
  EXPECT_NE(ue_antenna_positions(s, a)[0], ue_antenna_positions(s, b)[0]);
  s.ue.turns_with_robot = false;
  s.ue.fixed_yaw_rad = 0.4;
  EXPECT_EQ(ue_antenna_positions(s, a)[0], ue_antenna_positions(s, b)[0]);
  const auto json = to_json(s);
  const auto back = scenario_from_json(json, "round trip");
  EXPECT_FALSE(back.ue.turns_with_robot);
  EXPECT_EQ(back.ue.fixed_yaw_rad, 0.4);
}

TEST(scenario, training_may_be_a_uniform_survey) {
  scenario s = preset("lab-los");
  s.train_trajectory.kind = trajectory_kind::uniform;
  s.test_trajectory.kind = trajectory_kind::uniform;
  EXPECT_NO_THROW(validate(s));
}

TEST(scenario, non_los_presets_have_a_weaker_direct_path_than_los) {
  const auto los = measure_channel_stats(preset("lab-los"), 0, 40, 1);
  const auto nlos = measure_channel_stats(preset("livingroom-nlos"), 0, 40, 1);
  const auto multipoint = measure_channel_stats(preset("livingroom-multipoint"), 0, 40, 1);
  // Same room, AP, furniture: only the TV differs, so the K-factor must drop by many dB.
  EXPECT_LT(nlos.k_factor_db, multipoint.k_factor_db - 10.0);
  EXPECT_GT(los.k_factor_db, nlos.k_factor_db);
  // Spatial correlation decays with displacement.
  EXPECT_GT(los.correlation_1cm, los.correlation_5cm);
  EXPECT_GT(los.correlation_5cm, los.correlation_30cm);
}

}  // namespace
}  // namespace csipos::sim
