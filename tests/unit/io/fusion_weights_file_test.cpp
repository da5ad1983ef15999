// SPDX-License-Identifier: MIT
#include "csipos/core/error.h"
#include "csipos/io/fusion_weights_file.h"
#include "csipos/io/prediction_file.h"
#include "dataset_test_support.h"

#include <H5Cpp.h>

#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace csipos::io {
namespace {

using testing::HasSubstr;

fusion_weights_file two_maps() {
  fusion_weights_file w;
  w.num_dims = 2;
  w.slots = {{.ap = "AP1", .tx = 0}, {.ap = "AP2", .tx = std::nullopt}};  // AP2: a network of every TX antenna
  w.grid_points = {0, 0, 1, 0, 0, 1};                                  // K = 3
  for (int i = 0; i < 12; ++i) w.weights.push_back(0.25 * i - 1.0);   // [2, 2 x 3]
  w.residual_covariance = {0.01, 0.002, 0.002, 0.04};
  w.source = "train.h5";
  w.source_fingerprint = "abc";
  w.num_fit_rows = 300;
  w.best_epoch = 7;
  w.averaging_mde_m = 0.2;
  w.validation_mde_m = 0.15;
  return w;
}

TEST(fusion_weights_file, round_trips_every_field) {
  testing_support::temp_dir dir("weights");
  const auto w = two_maps();
  write_fusion_weights_file(dir / "w.h5", w);
  const auto r = read_fusion_weights_file(dir / "w.h5");
  EXPECT_EQ(r.num_dims, 2);
  EXPECT_EQ(r.slots, w.slots);
  EXPECT_EQ(r.grid_points, w.grid_points);
  EXPECT_EQ(r.weights, w.weights);
  EXPECT_EQ(r.residual_covariance, w.residual_covariance);
  EXPECT_EQ(r.source, "train.h5");
  EXPECT_EQ(r.source_fingerprint, "abc");
  EXPECT_EQ(r.num_fit_rows, 300u);
  EXPECT_EQ(r.best_epoch, 7);
  EXPECT_EQ(r.averaging_mde_m, 0.2);
  EXPECT_EQ(r.validation_mde_m, 0.15);
}

TEST(fusion_weights_file, the_writer_refuses_what_the_reader_would) {
  testing_support::temp_dir dir("weights");
  auto w = two_maps();
  w.slots[1] = w.slots[0];
  EXPECT_THAT([&] { write_fusion_weights_file(dir / "w.h5", w); }, testing::ThrowsMessage<error>(HasSubstr("(AP 'AP1', TX 0) appears twice")));
  w = two_maps();
  w.weights.pop_back();
  EXPECT_THAT([&] { write_fusion_weights_file(dir / "w.h5", w); }, testing::ThrowsMessage<error>(HasSubstr("/weights has 11 values")));
  w = two_maps();
  w.residual_covariance = {0.01, 0.5, 0.5, 0.04};
  EXPECT_THAT([&] { write_fusion_weights_file(dir / "w.h5", w); }, testing::ThrowsMessage<error>(HasSubstr("not positive semi-definite")));
  // In 3-D, every 2 x 2 minor of this matrix is positive semi-definite, the matrix is not.
  w = two_maps();
  w.num_dims = 3;
  w.grid_points = {0, 0, 0, 1, 0, 0};
  w.weights.assign(3 * 2 * 2, 0.1);
  w.residual_covariance = {1, 0.9, 0.9, 0.9, 1, -0.9, 0.9, -0.9, 1};
  EXPECT_THAT([&] { write_fusion_weights_file(dir / "w.h5", w); }, testing::ThrowsMessage<error>(HasSubstr("not positive semi-definite")));
  w.residual_covariance = {1, 0.5, 0.5, 0.5, 1, 0.5, 0.5, 0.5, 1};
  write_fusion_weights_file(dir / "w3.h5", w);
  EXPECT_EQ(read_fusion_weights_file(dir / "w3.h5").num_dims, 3);
  w.weights[4] = std::nan("");
  EXPECT_THAT([&] { write_fusion_weights_file(dir / "w.h5", w); }, testing::ThrowsMessage<error>(HasSubstr("/weights value 4 is nan")));
  EXPECT_FALSE(std::filesystem::exists(dir / "w.h5"));
  EXPECT_FALSE(std::filesystem::exists(dir / "w.h5.partial"));
}

// A damaged file: each edit made with HDF5 directly on a good one.
TEST(fusion_weights_file, the_reader_names_the_file_and_the_problem) {
  testing_support::temp_dir dir("weights");
  write_fusion_weights_file(dir / "w.h5", two_maps());
  const auto damaged = [&](const char* name, auto edit) {
    std::filesystem::copy_file(dir / "w.h5", dir / name);
    {
      H5::H5File f((dir / name).string(), H5F_ACC_RDWR);
      edit(f);
    }
    return dir / name;
  };
  const auto a = damaged("a.h5", [](H5::H5File& f) { f.unlink("slot/1"); });
  EXPECT_THAT([&] { read_fusion_weights_file(a); }, testing::ThrowsMessage<error>(HasSubstr("/weights has 12 values; must be [D, B' K] = [2, 3]")));
  const auto b = damaged("b.h5", [](H5::H5File& f) { f.unlink("residual_covariance"); });
  EXPECT_THAT([&] { read_fusion_weights_file(b); }, testing::ThrowsMessage<error>(HasSubstr("b.h5': missing /residual_covariance")));
  const auto c = damaged("c.h5", [](H5::H5File& f) {
    f.removeAttr("format");
    f.createAttribute("format", H5::StrType(H5::PredType::C_S1, 5), H5::DataSpace()).write(H5::StrType(H5::PredType::C_S1, 5), "other");
  });
  EXPECT_THAT([&] { read_fusion_weights_file(c); }, testing::ThrowsMessage<error>(HasSubstr("not a csipos NN fusion weights file")));
  EXPECT_THAT([&] { read_fusion_weights_file(dir / "none.h5"); }, testing::ThrowsMessage<error>(HasSubstr("none.h5")));
}

// Predictions say which receiver's network made them, so NN fusion's weights can name their maps.
TEST(prediction_file, records_the_networks_receiver) {
  testing_support::temp_dir dir("weights");
  prediction_file p;
  p.num_rows = 1;
  p.positions_est = {1.0, 2.0};
  p.source_rows = {0};
  p.receiver = receiver_id{.ap = "AP2", .tx = 1};
  write_prediction_file(dir / "p.h5", p);
  EXPECT_EQ(read_prediction_file(dir / "p.h5").receiver, p.receiver);
  p.receiver->tx = std::nullopt;  // a network of every TX antenna
  write_prediction_file(dir / "a.h5", p);
  EXPECT_EQ(read_prediction_file(dir / "a.h5").receiver, p.receiver);
  p.receiver.reset();  // every AP stacked, or fused
  write_prediction_file(dir / "q.h5", p);
  EXPECT_EQ(read_prediction_file(dir / "q.h5").receiver, std::nullopt);
}

}  // namespace
}  // namespace csipos::io
