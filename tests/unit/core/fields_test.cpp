// SPDX-License-Identifier: MIT
// A field list drives writing, reading and validating: what is written is read back field for
// field, a missing field is named, and a range error names the field and states the range.
#include "csipos/core/fields.h"
#include "csipos/nn/model.h"
#include "csipos/pipeline/augmentation.h"

#include <cmath>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace csipos {
namespace {

// A configuration with every kind of field, its enumeration named by to_string/parse.
enum class colour { red, green };
std::string to_string(colour c) { return c == colour::red ? "red" : "green"; }
void parse(const std::string& name, colour& out) {
  if (name == "red") out = colour::red;
  else if (name == "green") out = colour::green;
  else raise("unknown colour '{}'; must be red or green", name);
}

struct inner_config {
  double size_m = 1.0;
  bool operator==(const inner_config&) const = default;
};
template <typename V, typename C>
  requires std::is_same_v<std::remove_const_t<C>, inner_config>
void visit_fields(V& v, C& c) {
  v.field("size_m", c.size_m, {.min = 0, .min_open = true});
}

struct outer_config {
  colour paint = colour::red;
  std::optional<int> index = 3;
  std::vector<int> widths{4, 4};
  std::vector<colour> palette{colour::red};
  std::string name = "a";
  bool on = false;
  inner_config inner;
  bool operator==(const outer_config&) const = default;
};
template <typename V, typename C>
  requires std::is_same_v<std::remove_const_t<C>, outer_config>
void visit_fields(V& v, C& c) {
  v.field("paint", c.paint, {});
  v.field("index", c.index, {.min = 0});
  v.field("widths", c.widths, {.min = 1, .min_count = 2, .max_count = 2});
  v.field("palette", c.palette, {});
  v.field("name", c.name, {});
  v.field("on", c.on, {});
  v.section("inner", c.inner);
}

TEST(fields, enumerations_optionals_vectors_and_sections_survive_a_round_trip) {
  outer_config a{.paint = colour::green,
                 .index = std::nullopt,
                 .widths = {7, 9},
                 .palette = {colour::green, colour::red},
                 .name = "b",
                 .on = true,
                 .inner = {.size_m = 2.5}};
  nlohmann::json j;
  json_field_writer w(j);
  visit_fields(w, a);
  EXPECT_EQ(j["paint"], "green");  // by name, not by number
  EXPECT_TRUE(j["index"].is_null());
  EXPECT_EQ(j["palette"][0], "green");
  EXPECT_EQ(j["inner"]["size_m"], 2.5);
  outer_config b;
  json_field_reader r(j, "f");
  visit_fields(r, b);
  EXPECT_EQ(b, a);
  a.index = 0;
  json_field_writer w2(j);
  visit_fields(w2, a);
  visit_fields(r, b);
  EXPECT_EQ(b.index, 0);
}

TEST(fields, a_bad_file_names_the_field) {
  nlohmann::json j;
  outer_config c;
  json_field_writer w(j);
  visit_fields(w, c);
  j["paint"] = "blue";
  json_field_reader r(j, "cfg.json");
  EXPECT_THAT([&] { visit_fields(r, c); },
              testing::ThrowsMessage<error>(testing::HasSubstr("cfg.json: field 'paint': unknown colour 'blue'")));
  j["paint"] = "red";
  j["inner"].erase("size_m");
  EXPECT_THAT([&] { visit_fields(r, c); },
              testing::ThrowsMessage<error>(testing::HasSubstr("cfg.json, inner: field 'size_m' is missing")));
  // Files written before a field existed: the missing field keeps its value.
  json_field_reader lenient(j, "old.json", true);
  c.inner.size_m = 4.0;
  visit_fields(lenient, c);
  EXPECT_EQ(c.inner.size_m, 4.0);
  j.erase("inner");
  EXPECT_THAT([&] { visit_fields(r, c); },
              testing::ThrowsMessage<error>(testing::HasSubstr("cfg.json: section 'inner' is missing")));
}

TEST(fields, numbers_of_the_wrong_kind_are_refused_not_converted) {
  outer_config c;
  nlohmann::json good;
  json_field_writer w(good);
  visit_fields(w, c);
  json_field_reader r(good, "f");
  visit_fields(r, c);
  for (const nlohmann::json& bad : {nlohmann::json(1.9), nlohmann::json(true), nlohmann::json(4294967296LL), nlohmann::json("3")}) {
    auto j = good;
    j["index"] = bad;
    json_field_reader rb(j, "f");
    EXPECT_THAT([&] { visit_fields(rb, c); }, testing::ThrowsMessage<error>(testing::HasSubstr("field 'index'"))) << bad.dump();
  }
  auto j = good;
  j["on"] = 1;  // a number for a flag
  json_field_reader rb(j, "f");
  EXPECT_THAT([&] { visit_fields(rb, c); }, testing::ThrowsMessage<error>(testing::HasSubstr("field 'on' has the wrong type")));
  j = good;
  j["inner"]["size_m"] = 3;  // a whole number is a fine double
  json_field_reader ri(j, "f");
  visit_fields(ri, c);
  EXPECT_EQ(c.inner.size_m, 3.0);
}

TEST(fields, the_validator_checks_vectors_optionals_and_sections) {
  outer_config c;
  field_validator v("outer_config");
  visit_fields(v, c);  // the defaults are valid
  c.widths = {1, 2, 3};
  EXPECT_THAT([&] { visit_fields(v, c); },
              testing::ThrowsMessage<error>(testing::HasSubstr("outer_config::widths has 3 entries; must have 2")));
  c.widths = {1, 0};
  EXPECT_THAT([&] { visit_fields(v, c); },
              testing::ThrowsMessage<error>(testing::HasSubstr("outer_config::widths[1] = 0; must be >= 1")));
  c.widths = {1, 1};
  c.index = -2;
  EXPECT_THAT([&] { visit_fields(v, c); },
              testing::ThrowsMessage<error>(testing::HasSubstr("outer_config::index = -2; must be >= 0")));
  c.index = std::nullopt;  // empty is always allowed
  c.inner.size_m = 0;
  EXPECT_THAT([&] { visit_fields(v, c); },
              testing::ThrowsMessage<error>(testing::HasSubstr("inner::size_m = 0; must be > 0")));
}

TEST(fields, ranges_read_as_they_check) {
  const field_info positive{.min = 0, .min_open = true}, unit{.min = 0, .max = 1, .max_open = true}, any{};
  EXPECT_EQ(range_text(positive), "must be > 0");
  EXPECT_EQ(range_text(unit), "must be in [0, 1)");
  EXPECT_EQ(range_text(any), "");
  EXPECT_FALSE(in_range(0.0, positive));
  EXPECT_TRUE(in_range(1e-9, positive));
  EXPECT_TRUE(in_range(0.0, unit));
  EXPECT_FALSE(in_range(1.0, unit));
  EXPECT_FALSE(in_range(std::nan(""), any));
  // No field means "unbounded" by an infinity: it is out of every range, and said so.
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(in_range(inf, positive));
  EXPECT_FALSE(in_range(-inf, any));
  EXPECT_EQ(range_text_for(inf, positive), "must be finite and > 0");
  EXPECT_EQ(range_text_for(inf, any), "must be finite");
  EXPECT_EQ(range_text_for(inf, unit), "must be in [0, 1)");  // the range itself excludes it
  EXPECT_EQ(range_text_for(-inf, positive), "must be > 0");
  EXPECT_EQ(range_text_for(std::nan(""), any), "must be a finite number");
}

TEST(fields, every_written_training_field_is_read_back) {
  nn::training_config a;
  a.epochs = 7;
  a.batch_size = 33;
  a.learning_rate = 3e-4;
  a.final_lr_fraction = 0.5;
  a.weight_decay = 1e-5;
  a.validation_fraction = 0.25;
  a.calibration_fraction = 0.2;
  a.calibration_stretches = 5;
  a.patience = 4;
  a.seed = 99;
  a.precision = nn::training_precision::bf16;
  a.threads = 3;
  nlohmann::ordered_json j;
  json_field_writer w(j);
  nn::visit_fields(w, a);
  EXPECT_EQ(j.size(), 12u);
  EXPECT_EQ(j["precision"], "bf16");
  nn::training_config b;
  json_field_reader r(j, "t");
  nn::visit_fields(r, b);
  EXPECT_EQ(b.epochs, 7);
  EXPECT_EQ(b.batch_size, 33);
  EXPECT_EQ(b.learning_rate, 3e-4);
  EXPECT_EQ(b.final_lr_fraction, 0.5);
  EXPECT_EQ(b.weight_decay, 1e-5);
  EXPECT_EQ(b.validation_fraction, 0.25);
  EXPECT_EQ(b.calibration_fraction, 0.2);
  EXPECT_EQ(b.calibration_stretches, 5);
  EXPECT_EQ(b.patience, 4);
  EXPECT_EQ(b.seed, 99u);
  EXPECT_EQ(b.precision, nn::training_precision::bf16);
  EXPECT_EQ(b.threads, 3);
  j.erase("patience");
  EXPECT_THAT([&] { nn::visit_fields(r, b); },
              testing::ThrowsMessage<error>(testing::HasSubstr("t: field 'patience' is missing")));
}

TEST(fields, the_validator_names_the_field_and_its_range) {
  pipeline::augmentation_config c;
  c.snr_db = 120;
  field_validator v("augmentation_config");
  EXPECT_THAT([&] { pipeline::visit_fields(v, c); },
              testing::ThrowsMessage<error>(testing::HasSubstr("augmentation_config::snr_db = 120; must be in [0, 80]")));
  nn::training_config t;
  t.learning_rate = 0;
  field_validator vt("training_config");
  EXPECT_THAT([&] { nn::visit_fields(vt, t); },
              testing::ThrowsMessage<error>(testing::HasSubstr("training_config::learning_rate = 0; must be in (0, 1]")));
}

}  // namespace
}  // namespace csipos
