// SPDX-License-Identifier: MIT
// The covariance calibration is fitted on the training rows held back from training and on
// nothing else: the held-back rows teach the network nothing (not even the grid), their truths
// alone move the calibration, and predict states the calibrated variance (or, asked, the raw one).
#include "csipos/io/dataset.h"
#include "csipos/model/model.h"
#include "csipos/pipeline/campaign.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>

namespace csipos::model {
namespace {

class calibration_test : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = std::filesystem::temp_directory_path() / ("csipos-calibration-" + std::to_string(::getpid()));
    pipeline::campaign_request r;
    r.scenario = sim::preset("lab-los");
    r.num_train = 400;
    r.num_test = 60;
    r.out_dir = dir_;
    pipeline::simulate_campaign(r);
    spec_.network.hidden = {32, 16, 16, 16, 16};
    spec_.grid.counts = {6, 6};
    spec_.training.epochs = 3;
    spec_.training.batch_size = 32;
    spec_.training.calibration_fraction = 0.25;
    spec_.training.precision = nn::training_precision::f32;
    spec_.training.threads = 1;
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(dir_); }

  // train.h5 with the truths of `rows` moved 3 m along x: the CSI, and so every feature, is
  // unchanged.
  static std::filesystem::path with_moved_truths(const std::vector<std::size_t>& rows, const std::string& name) {
    const io::dataset_reader in(dir_ / "train.h5");
    const auto path = dir_ / name;
    io::dataset_writer out(path, in.header());
    const auto& h = in.header();
    auto chunk = in.read(0, in.num_samples());
    const auto d = static_cast<std::size_t>(h.num_dims);
    for (const auto i : rows) chunk.positions[i * d] += 3.0;
    out.append(chunk);
    out.commit();
    return path;
  }

  static inline std::filesystem::path dir_;
  static inline model_spec spec_;
};

TEST_F(calibration_test, the_held_back_rows_alone_move_the_calibration) {
  const io::dataset_reader train(dir_ / "train.h5"), test(dir_ / "test.h5");
  const auto m = train_model(train, spec_);
  ASSERT_TRUE(m.calibration.fitted());
  // A quarter of the 400 rows, the last 5 of each stretch of 20: rows 15-19, 35-39, ...
  EXPECT_EQ(m.calibration.num_rows, 100u);
  std::vector<std::size_t> held;
  std::vector<std::int64_t> ranges;
  for (std::size_t s = 0; s < 20; ++s) {
    for (std::size_t r = 20 * s + 15; r < 20 * s + 20; ++r) held.push_back(r);
    ranges.insert(ranges.end(), {static_cast<std::int64_t>(20 * s + 15), static_cast<std::int64_t>(20 * s + 20)});
  }
  EXPECT_EQ(m.calibration_rows, ranges);
  EXPECT_EQ(m.report.num_train, 300u);
  ASSERT_EQ(m.held_back.num_rows, 100u);
  EXPECT_EQ(m.held_back.source_rows, std::vector<std::int64_t>(held.begin(), held.end()));

  // Poisoned truths on the held-back rows only: the network is the same to the last bit (those
  // rows never trained), and the calibration is another (it is fitted on them).
  const io::dataset_reader poisoned(with_moved_truths(held, "poisoned-held.h5"));
  const auto p = train_model(poisoned, spec_);
  const auto clean_test = predict(m, test, 1, stated_covariance::raw), poisoned_test = predict(p, test, 1, stated_covariance::raw);
  EXPECT_EQ(clean_test.probmaps, poisoned_test.probmaps);
  // Truths 3 m from where they were: only far wider ellipses cover them.
  EXPECT_GT(p.calibration.variance_scale, 2 * m.calibration.variance_scale);

  // The test rows play no part: predict states the model's calibration, whatever the data.
  const auto calibrated = predict(m, test, 1);
  EXPECT_DOUBLE_EQ(calibrated.variance_scale, m.calibration.variance_scale);
  ASSERT_EQ(calibrated.variance.size(), clean_test.variance.size());
  for (std::size_t i = 0; i < calibrated.variance.size(); ++i) {
    EXPECT_DOUBLE_EQ(calibrated.variance[i], m.calibration.variance_scale * clean_test.variance[i]);
  }
  EXPECT_EQ(clean_test.variance_scale, 1.0);
}

TEST_F(calibration_test, too_few_rows_hold_nothing_back) {
  auto s = spec_;
  s.training.calibration_fraction = 0.1;  // 40 rows < 50: every row trains
  const auto m = train_model(io::dataset_reader(dir_ / "train.h5"), s);
  EXPECT_FALSE(m.calibration.fitted());
  EXPECT_TRUE(m.calibration_rows.empty());
  EXPECT_EQ(m.report.num_train, 400u);
  s.training.calibration_fraction = 0.0;
  EXPECT_FALSE(train_model(io::dataset_reader(dir_ / "train.h5"), s).calibration.fitted());
}

}  // namespace
}  // namespace csipos::model
