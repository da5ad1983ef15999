// SPDX-License-Identifier: MIT
// The deployed path (locator: features -> folded networks -> fusion) gives the same positions
// as the file-based path (predict -> fuse_predictions) on the same data.
#include "csipos/core/error.h"
#include "csipos/io/checkpoint_file.h"
#include "csipos/model/checkpoint.h"
#include "csipos/model/locator.h"
#include "csipos/pipeline/campaign.h"
#include "csipos/pipeline/prediction_fusion.h"

#include <H5Cpp.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <fmt/format.h>

#include <cmath>
#include <limits>

namespace csipos::model {
namespace {

class locator_test : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = std::filesystem::temp_directory_path() / ("csipos-locator-" + std::to_string(::getpid()));
    pipeline::campaign_request r;
    r.scenario = sim::preset("livingroom-multipoint");
    r.num_train = 300;
    r.num_test = 40;
    r.out_dir = dir_;
    pipeline::simulate_campaign(r);
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(dir_); }

  static trained_model tiny_model(const io::dataset_reader& train, int ap, int tx) {
    model_spec s;
    s.input.features.type = features::feature_type::autocorr_freq;
    s.input.features.compact = true;
    s.input.ap = std::to_string(ap);
    s.input.tx = tx;
    s.network.hidden = {24, 20, 16, 12, 12};
    s.training.epochs = 2;
    s.training.batch_size = 32;
    s.grid.counts = {5, 5};
    return train_model(train, s);
  }

  static inline std::filesystem::path dir_;
};

TEST_F(locator_test, single_network_matches_predict) {
  const io::dataset_reader train(dir_ / "train.h5"), test(dir_ / "test.h5");
  auto m = tiny_model(train, 1, 0);
  const auto p = predict(m, test, 2);
  std::vector<inference_model> nets;
  nets.push_back(to_inference(m));
  locator_config config;
  config.threads = 2;
  locator loc(std::move(nets), test.header(), config);
  const auto chunk = test.read(0, test.num_samples());
  std::vector<double> x(chunk.num_samples * 2), v(chunk.num_samples * 2);
  loc.locate(chunk, x, v);
  ASSERT_EQ(p.num_rows, test.num_samples());
  for (std::size_t i = 0; i < p.num_rows * 2; ++i) {
    EXPECT_NEAR(x[i], p.positions_est[i], 1e-5);
    EXPECT_NEAR(v[i], p.variance[i], 1e-5);
  }
  // One row at a time gives the same answer as the batch.
  std::vector<double> x1(2), v1(2);
  loc.locate(test.read(7, 1), x1, v1);
  EXPECT_NEAR(x1[0], x[14], 1e-5);
  EXPECT_NEAR(x1[1], x[15], 1e-5);
}

TEST_F(locator_test, fused_networks_match_fuse_predictions) {
  const io::dataset_reader train(dir_ / "train.h5"), test(dir_ / "test.h5");
  std::vector<trained_model> nets;
  std::vector<io::prediction_file> preds;
  for (int ap = 0; ap < 2; ++ap) {
    nets.push_back(tiny_model(train, ap, 1));
    preds.push_back(predict(nets.back(), test, 2));
  }
  for (const auto method : {fusion::method::averaging, fusion::method::gaussian_conflation,
                            fusion::method::probability_conflation}) {
    const auto expected = pipeline::fuse_predictions(preds, method).predictions;
    for (const auto precision : {nn::weight_precision::f32, nn::weight_precision::f16}) {
      std::vector<inference_model> again;
      for (const auto& n : nets) again.push_back(to_inference(n));
      locator_config config;
      config.method = method;
      config.precision = precision;
      locator loc(std::move(again), test.header(), config);
      const auto chunk = test.read(0, test.num_samples());
      std::vector<double> x(chunk.num_samples * 2), v(chunk.num_samples * 2);
      loc.locate(chunk, x, v);
      // f16 weights move positions by well under a millimetre on these small nets.
      const double tol = precision == nn::weight_precision::f32 ? 1e-5 : 2e-3;
      for (std::size_t i = 0; i < expected.num_rows * 2; ++i) EXPECT_NEAR(x[i], expected.positions_est[i], tol) << fusion::to_string(method);
    }
  }
}

// The deployed path reads a checkpoint's inference form without LibTorch: the same card and the
// same folded weights, bit for bit, as folding the loaded LibTorch network; so the same
// positions.
TEST_F(locator_test, the_checkpoints_inference_form_is_the_folded_network) {
  const io::dataset_reader train(dir_ / "train.h5"), test(dir_ / "test.h5");
  const auto m = tiny_model(train, 1, 0);
  save_model(m, dir_ / "m.ckpt");
  const auto stored = load_inference_model(dir_ / "m.ckpt");
  const auto folded = to_inference(load_model(dir_ / "m.ckpt"));
  ASSERT_EQ(stored.layers.size(), 6u);
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(stored.layers[i].weight, folded.layers[i].weight) << i;
    EXPECT_EQ(stored.layers[i].bias, folded.layers[i].bias) << i;
    EXPECT_EQ(stored.layers[i].relu, folded.layers[i].relu) << i;
  }
  EXPECT_EQ(stored.spec, m.spec);
  EXPECT_EQ(stored.grid.points, m.grid.points);
  EXPECT_EQ(stored.used_subcarriers, m.used_subcarriers);
  locator_config config;
  config.threads = 1;
  std::vector<inference_model> a{stored}, b{folded};
  locator la(std::move(a), test.header(), config), lb(std::move(b), test.header(), config);
  const auto chunk = test.read(0, test.num_samples());
  std::vector<double> xa(chunk.num_samples * 2), va(xa.size()), xb(xa.size()), vb(xa.size());
  la.locate(chunk, xa, va);
  lb.locate(chunk, xb, vb);
  EXPECT_EQ(xa, xb);
  EXPECT_EQ(va, vb);
}

// A damaged header or layer is caught by the checkpoint's checksum, and a checkpoint of an
// earlier csipos (a bare LibTorch archive) is refused by the Torch-free reader with the way out,
// while load_model still reads it.
TEST_F(locator_test, damaged_and_earlier_checkpoints) {
  const io::dataset_reader train(dir_ / "train.h5");
  const auto m = tiny_model(train, 0, 0);
  save_model(m, dir_ / "ok.ckpt");
  std::filesystem::copy_file(dir_ / "ok.ckpt", dir_ / "bad.ckpt", std::filesystem::copy_options::overwrite_existing);
  {
    // One float of layer 3's bias changed in place.
    auto c = io::read_checkpoint_file(dir_ / "ok.ckpt", true);
    c.layers[3].bias[0] += 1.0f;
    const auto good = io::read_checkpoint_file(dir_ / "ok.ckpt", true);
    io::write_checkpoint_file(dir_ / "bad.ckpt", c);
    // Restore the recorded checksum of the undamaged file, so only the data differs.
    H5::H5File f((dir_ / "bad.ckpt").string(), H5F_ACC_RDWR);
    f.removeAttr("xxh3_64");
    H5::H5File g((dir_ / "ok.ckpt").string(), H5F_ACC_RDONLY);
    std::string recorded;
    const auto a = g.openAttribute("xxh3_64");
    a.read(a.getStrType(), recorded);
    const auto t = H5::StrType(H5::PredType::C_S1, recorded.size());
    f.createAttribute("xxh3_64", t, H5::DataSpace(H5S_SCALAR)).write(t, recorded);
  }
  EXPECT_THAT([&] { load_inference_model(dir_ / "bad.ckpt"); },
              testing::ThrowsMessage<error>(testing::HasSubstr("do not match their checksum")));
  // A non-finite weight is never written: NaN, either infinity, in any layer's weights or biases.
  for (const float bad : {std::nanf(""), HUGE_VALF, -HUGE_VALF}) {
    for (std::size_t i : {std::size_t{0}, std::size_t{5}}) {
      auto c = io::read_checkpoint_file(dir_ / "ok.ckpt", true);
      (i == 0 ? c.layers[i].weight.back() : c.layers[i].bias.front()) = bad;
      EXPECT_THAT([&] { io::write_checkpoint_file(dir_ / "nan.ckpt", c); },
                  testing::ThrowsMessage<error>(testing::HasSubstr(fmt::format("/inference/{} holds a non-finite value", i))));
    }
  }
  {
    auto c = io::read_checkpoint_file(dir_ / "ok.ckpt", true);
    c.layers[2].weight[7] = std::numeric_limits<float>::max();  // large, and finite
    c.layers[2].weight[8] = std::numeric_limits<float>::denorm_min();
    EXPECT_NO_THROW(io::write_checkpoint_file(dir_ / "big.ckpt", c));
  }
  // As an earlier csipos wrote it: the LibTorch archive alone, with the metadata inside.
  m.model.save(dir_ / "old.ckpt", io::read_checkpoint_file(dir_ / "ok.ckpt", false).metadata);
  EXPECT_TRUE(io::is_torch_archive(dir_ / "old.ckpt"));
  EXPECT_THAT([&] { load_inference_model(dir_ / "old.ckpt"); },
              testing::ThrowsMessage<error>(testing::HasSubstr("csipos upgrade-model --in")));
  const auto old = load_model(dir_ / "old.ckpt");
  EXPECT_EQ(old.spec, m.spec);
  save_model(old, dir_ / "upgraded.ckpt");
  EXPECT_EQ(load_inference_model(dir_ / "upgraded.ckpt").layers[5].bias, to_inference(m).layers[5].bias);
}

}  // namespace
}  // namespace csipos::model
