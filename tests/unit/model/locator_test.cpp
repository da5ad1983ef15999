// SPDX-License-Identifier: MIT
// The deployed path (locator: features -> folded networks -> fusion) gives the same positions
// as the file-based path (predict -> fuse_predictions) on the same data.
#include "csipos/model/locator.h"
#include "csipos/pipeline/campaign.h"
#include "csipos/pipeline/prediction_fusion.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>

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
    s.input.ap = ap;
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
  std::vector<trained_model> nets;
  nets.push_back(std::move(m));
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
      std::vector<trained_model> again;  // the same seed trains the same weights
      for (int ap = 0; ap < 2; ++ap) again.push_back(tiny_model(train, ap, 1));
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

}  // namespace
}  // namespace csipos::model
