// SPDX-License-Identifier: MIT
// A field list drives writing, reading and validating: what is written is read back field for
// field, a missing field is named, and a range error names the field and states the range.
#include "csipos/core/fields.h"
#include "csipos/nn/model.h"
#include "csipos/pipeline/augmentation.h"

#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace csipos {
namespace {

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
}

TEST(fields, every_written_training_field_is_read_back) {
  nn::training_config a;
  a.epochs = 7;
  a.batch_size = 33;
  a.learning_rate = 3e-4;
  a.final_lr_fraction = 0.5;
  a.weight_decay = 1e-5;
  a.validation_fraction = 0.25;
  a.patience = 4;
  a.seed = 99;
  a.threads = 3;
  nlohmann::ordered_json j;
  json_field_writer w(j);
  nn::visit_fields(w, a);
  EXPECT_EQ(j.size(), 9u);
  nn::training_config b;
  json_field_reader r(j, "t");
  nn::visit_fields(r, b);
  EXPECT_EQ(b.epochs, 7);
  EXPECT_EQ(b.batch_size, 33);
  EXPECT_EQ(b.learning_rate, 3e-4);
  EXPECT_EQ(b.final_lr_fraction, 0.5);
  EXPECT_EQ(b.weight_decay, 1e-5);
  EXPECT_EQ(b.validation_fraction, 0.25);
  EXPECT_EQ(b.patience, 4);
  EXPECT_EQ(b.seed, 99u);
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
              testing::ThrowsMessage<error>(testing::HasSubstr("training_config::learning_rate = 0; must be > 0")));
}

}  // namespace
}  // namespace csipos
