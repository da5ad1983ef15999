// SPDX-License-Identifier: MIT
// A fusion rule's calibration on disk: what fuse writes the service reads back exactly; a file
// that is not one, or not a fitted calibration of a rule that has one, is refused naming why.
#include "csipos/core/error.h"
#include "csipos/pipeline/fusion_calibration_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <functional>
#include <unistd.h>

namespace csipos::pipeline {
namespace {

using testing::HasSubstr;

fusion_calibration_file sample() {
  fusion_calibration_file f;
  f.calibration.rule = fusion::method::gaussian_conflation_full;
  f.calibration.receivers = {{.ap = "AP1", .tx = 0}, {.ap = "AP2", .tx = std::nullopt}};
  f.calibration.calibration = {.variance_scale = 1.5, .level_scales = {0.6, 1.7, 2.2}, .num_rows = 1600,
                               .raw_covered = {0.6, 0.8, 0.85}, .gaussian_covered = {0.55, 0.88, 0.92},
                               .calibrated_covered = {0.5, 0.9, 0.95}};
  f.source = "survey.h5";
  f.source_fingerprint = "16000 rows, positions fnv1a 0123";
  return f;
}

class fusion_calibration_file_test : public testing::Test {
 protected:
  std::filesystem::path dir_ = std::filesystem::temp_directory_path() / ("csipos-fcal-" + std::to_string(::getpid()));
  void SetUp() override { std::filesystem::create_directories(dir_); }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  // `sample()` written, its JSON changed by `edit`, written back as `name`.
  std::filesystem::path edited(const std::string& name, const std::function<void(nlohmann::json&)>& edit) {
    const auto path = dir_ / name;
    write_fusion_calibration_file(path, sample());
    nlohmann::json j;
    std::ifstream(path) >> j;
    edit(j);
    std::ofstream(path) << j.dump();
    return path;
  }
};

TEST_F(fusion_calibration_file_test, round_trips_exactly) {
  write_fusion_calibration_file(dir_ / "c.json", sample());
  const auto back = read_fusion_calibration_file(dir_ / "c.json");
  const auto want = sample();
  EXPECT_EQ(back.calibration.rule, want.calibration.rule);
  EXPECT_EQ(back.calibration.receivers, want.calibration.receivers);
  EXPECT_EQ(back.calibration.calibration, want.calibration.calibration);
  EXPECT_EQ(back.calibration.inputs_calibrated, true);
  EXPECT_EQ(back.source, want.source);
  EXPECT_EQ(back.source_fingerprint, want.source_fingerprint);
}

TEST_F(fusion_calibration_file_test, refuses_what_is_not_a_fitted_rule_calibration) {
  const std::pair<std::function<void(nlohmann::json&)>, std::string> cases[] = {
      {[](auto& j) { j["format"] = "csipos-dataset"; }, "not a csipos fusion calibration"},
      {[](auto& j) { j["version"] = 2; }, "fusion calibration version 2 (this csipos reads version 1)"},
      {[](auto& j) { j["rule"] = "median"; }, "field 'rule': unknown fusion method 'median'"},
      {[](auto& j) { j["rule"] = "nn"; }, "field 'rule' is 'nn'; NN fusion has no rule calibration"},
      {[](auto& j) { j["temperature"] = -1; }, "field 'temperature' is missing or not a positive number"},
      {[](auto& j) { j["receivers"] = nlohmann::json::array(); }, "field 'receivers' is missing or empty"},
      {[](auto& j) { j["receivers"][0]["tx"] = "9"; }, "receiver of AP 'AP1' has tx '9'; must be 0..7 or all"},
      {[](auto& j) { j["receivers"][0]["ap"] = "a/b"; }, "receiver AP name 'a/b' is not 1..64 printable characters"},
      {[](auto& j) { j["calibration"]["num_rows"] = 0; }, "the calibration is not fitted"},
      {[](auto& j) { j["calibration"]["variance_scale"] = -1; }, "calibration::variance_scale = -1"},
      {[](auto& j) { j["calibration"].erase("level_scales"); }, "field 'level_scales' is missing"},
  };
  int k = 0;
  for (const auto& [edit, why] : cases) {
    const auto path = edited("bad" + std::to_string(k++) + ".json", edit);
    EXPECT_THAT([&] { read_fusion_calibration_file(path); },
                testing::ThrowsMessage<error>(testing::AllOf(HasSubstr("cannot read '" + path.string() + "'"), HasSubstr(why))))
        << why;
  }
  std::ofstream(dir_ / "text.json") << "not json";
  EXPECT_THAT([&] { read_fusion_calibration_file(dir_ / "text.json"); }, testing::ThrowsMessage<error>(HasSubstr("not a JSON object")));
  auto unfitted = sample();
  unfitted.calibration.calibration = {};
  EXPECT_THAT([&] { write_fusion_calibration_file(dir_ / "u.json", unfitted); },
              testing::ThrowsMessage<error>(HasSubstr("the calibration is not fitted")));
  EXPECT_FALSE(std::filesystem::exists(dir_ / "u.json"));
}

}  // namespace
}  // namespace csipos::pipeline
