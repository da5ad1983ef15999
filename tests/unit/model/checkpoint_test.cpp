// SPDX-License-Identifier: MIT
// The checkpoint saves a model's whole spec through its field list: every field comes back as
// it was trained, files of metadata version 1 still load, and bad metadata names its field.
#include "csipos/io/checkpoint_file.h"
#include "csipos/model/checkpoint.h"
#include "csipos/core/error.h"
#include "csipos/pipeline/campaign.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <cmath>

namespace csipos::model {
namespace {

using testing::HasSubstr;

class checkpoint_test : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = std::filesystem::temp_directory_path() / ("csipos-checkpoint-" + std::to_string(::getpid()));
    pipeline::campaign_request r;
    r.scenario = sim::preset("livingroom-multipoint");
    r.num_train = 200;
    r.num_test = 10;
    r.out_dir = dir_;
    pipeline::simulate_campaign(r);
    // A spec with no field at its default, so a field that is not restored shows.
    model_spec s;
    s.input.features = {.type = features::feature_type::autocorr,
                        .delay = features::delay_method::ifft,
                        .num_taps = 8,
                        .first_tap = -1,
                        .per_tx = true,
                        .compact = false};
    s.input.ap = "1";  // by index, as `--ap 1`: the model stores the AP's name
    s.input.tx = 0;
    s.network.hidden = {16, 12, 12, 8, 8};
    s.training = {.epochs = 2, .batch_size = 32, .learning_rate = 2e-3, .final_lr_fraction = 0.1,
                  .weight_decay = 1e-4, .validation_fraction = 0.2, .calibration_fraction = 0.3, .patience = 3, .seed = 5,
                  .precision = nn::training_precision::bf16, .threads = 1};
    s.grid = {.counts = {4, 5}, .margin_m = 0.1, .file = ""};
    s.targets = {.epsilon_m = 0.01, .outside = grid::outside_policy::reject};
    s.augmentation = {.enabled = true, .rx_gain_std_db = 0.5, .snr_db = 25, .delay_max_samples = 0.25};
    model_ = new trained_model(train_model(io::dataset_reader(dir_ / "train.h5"), s));
    save_model(*model_, dir_ / "m.ckpt");
  }
  static void TearDownTestSuite() {
    delete model_;
    std::filesystem::remove_all(dir_);
  }

  // The metadata of the saved checkpoint, to be edited and saved again under `name`.
  static nlohmann::json metadata() {
    return nlohmann::json::parse(io::read_checkpoint_file(dir_ / "m.ckpt", false).metadata);
  }
  static std::filesystem::path resave(const nlohmann::json& j, const std::string& name) {
    const auto path = dir_ / name;
    model_->model.save(path, j.dump());
    return path;
  }

  static inline std::filesystem::path dir_;
  static inline trained_model* model_ = nullptr;
};

TEST_F(checkpoint_test, every_spec_field_comes_back) {
  const auto m = load_model(dir_ / "m.ckpt");
  EXPECT_EQ(model_->spec.input.ap, "AP2");
  EXPECT_EQ(m.spec, model_->spec);
  EXPECT_EQ(m.grid.shape, (std::vector<int>{4, 5}));
  EXPECT_EQ(m.grid.points, model_->grid.points);
  EXPECT_EQ(m.target_counts.inside, model_->target_counts.inside);
  EXPECT_EQ(m.target_counts.rejected, model_->target_counts.rejected);
  EXPECT_EQ(m.used_subcarriers, model_->used_subcarriers);
  EXPECT_EQ(m.dataset_fingerprint, model_->dataset_fingerprint);
  EXPECT_EQ(m.fingerprint_version, io::fingerprint_version);
  EXPECT_EQ(m.report.num_train, model_->report.num_train);
  EXPECT_EQ(m.report.best_epoch, model_->report.best_epoch);
  EXPECT_DOUBLE_EQ(m.report.best_validation_mean_m, model_->report.best_validation_mean_m);
  ASSERT_EQ(m.report.epochs.size(), 2u);  // the loss curve, epoch by epoch
  EXPECT_EQ(m.report.epochs[1].train_loss, model_->report.epochs[1].train_loss);
  EXPECT_DOUBLE_EQ(m.subcarrier_spacing_hz, 312.5e3);
  EXPECT_DOUBLE_EQ(m.carrier_hz, model_->carrier_hz);
  EXPECT_GT(m.carrier_hz, 0.0);
  EXPECT_EQ(m.report.precision, nn::training_precision::bf16);  // asked and used
  EXPECT_EQ(metadata()["version"], 8);
  EXPECT_EQ(metadata()["features"]["delay"], "ifft");  // enumerations by name
  // The calibration and its held-back rows, one range per stretch of the file.
  ASSERT_TRUE(model_->calibration.fitted());
  EXPECT_EQ(m.calibration, model_->calibration);
  EXPECT_EQ(m.calibration_rows, model_->calibration_rows);
  EXPECT_EQ(m.calibration_rows.size(), 2u * static_cast<std::size_t>(model_->spec.training.calibration_stretches));
}

// Before version 7 no model held rows back: it states its maps' raw covariance. A version-7 file
// without its calibration, or with a scale that is no factor, is refused.
TEST_F(checkpoint_test, version_6_metadata_is_uncalibrated) {
  auto j = metadata();
  j["version"] = 6;
  j.erase("calibration");
  j["training"].erase("calibration_fraction");
  const auto m = load_model(resave(j, "v6.ckpt"));
  EXPECT_FALSE(m.calibration.fitted());
  EXPECT_EQ(m.calibration.variance_scale, 1.0);
  EXPECT_TRUE(m.calibration_rows.empty());
  EXPECT_EQ(m.spec.training.calibration_fraction, 0.0);
  j["version"] = 8;
  EXPECT_THAT([&] { load_model(resave(j, "v7-missing.ckpt")); },
              testing::ThrowsMessage<error>(HasSubstr("section 'calibration' is missing")));
  j = metadata();
  j["calibration"]["variance_scale"] = -2.0;
  EXPECT_THAT([&] { load_model(resave(j, "v8-negative.ckpt")); },
              testing::ThrowsMessage<error>(HasSubstr("calibration::variance_scale = -2")));
  j = metadata();
  j["calibration"]["rows"] = {40, 50, 45, 60};
  EXPECT_THAT([&] { load_model(resave(j, "v8-rows.ckpt")); },
              testing::ThrowsMessage<error>(HasSubstr("calibration::rows[2] = 45; the rows must be ascending")));
  j["calibration"]["rows"] = {40, 50, 60};
  EXPECT_THAT([&] { load_model(resave(j, "v8-odd.ckpt")); },
              testing::ThrowsMessage<error>(HasSubstr("calibration::rows has 3 numbers")));
}

// Version 7 held back the file's tail, from "first_row" on: one range to the file's end.
TEST_F(checkpoint_test, version_7_metadata_held_back_the_tail) {
  auto j = metadata();
  j["version"] = 7;
  j["calibration"].erase("rows");
  j["calibration"]["first_row"] = 123;
  j["training"].erase("calibration_stretches");
  const auto m = load_model(resave(j, "v7.ckpt"));
  EXPECT_EQ(m.calibration_rows, (std::vector<std::int64_t>{123, std::numeric_limits<std::int64_t>::max()}));
  EXPECT_EQ(m.spec.training.calibration_stretches, 1);
  EXPECT_EQ(m.calibration, model_->calibration);
  j["calibration"]["first_row"] = "123";
  EXPECT_THAT([&] { load_model(resave(j, "v7-text.ckpt")); },
              testing::ThrowsMessage<error>(HasSubstr("calibration: field 'first_row' is missing or not a row number >= -1")));
}

// Before version 5 every model was VHT: the spacing is 312.5 kHz, the carrier unknown. A model
// of another spacing refuses the data (HE20 and VHT80 have one W and tone indices).
TEST_F(checkpoint_test, version_4_metadata_is_vht_and_the_spacing_is_checked) {
  auto j = metadata();
  j["version"] = 4;
  j["data"].erase("subcarrier_spacing_hz");
  j["data"].erase("carrier_hz");
  auto m = load_model(resave(j, "v4.ckpt"));
  EXPECT_DOUBLE_EQ(m.subcarrier_spacing_hz, 312.5e3);
  EXPECT_EQ(m.carrier_hz, 0.0);
  j["version"] = 5;
  EXPECT_THAT([&] { load_model(resave(j, "v5-missing.ckpt")); },
              testing::ThrowsMessage<error>(HasSubstr("field 'subcarrier_spacing_hz' is missing")));
  const io::dataset_reader test(dir_ / "test.h5");
  EXPECT_NO_THROW(check_compatible(m, test));
  m.subcarrier_spacing_hz = 78.125e3;
  EXPECT_THAT([&] { check_compatible(m, test); },
              testing::ThrowsMessage<error>(HasSubstr("model was trained on tones 78.125 kHz apart; '")));
}

// Before version 6 every model trained in float, and said nothing about it.
TEST_F(checkpoint_test, version_5_metadata_trained_in_float) {
  auto j = metadata();
  j["version"] = 5;
  j["training"].erase("precision");
  j["report"].erase("precision");
  const auto m = load_model(resave(j, "v5.ckpt"));
  EXPECT_EQ(m.spec.training.precision, nn::training_precision::f32);
  EXPECT_EQ(m.report.precision, nn::training_precision::f32);
  j["version"] = 6;
  EXPECT_THAT([&] { load_model(resave(j, "v6-missing.ckpt")); },
              testing::ThrowsMessage<error>(HasSubstr("field 'precision' is missing")));
}

TEST_F(checkpoint_test, version_1_metadata_still_loads) {
  // What version 1 wrote: -1 for every TX antenna, no grid counts or margin, no augmentation,
  // no loss curve.
  auto j = metadata();
  j["version"] = 1;
  j["tx"] = -1;
  j["grid"].erase("counts");
  j["grid"].erase("margin_m");
  j.erase("augmentation");
  j["report"].erase("train_loss");
  j["report"].erase("learning_rate");
  j["report"]["epochs_run"] = 2;
  const auto m = load_model(resave(j, "v1.ckpt"));
  EXPECT_FALSE(m.spec.input.tx.has_value());
  EXPECT_EQ(m.spec.grid.counts, (std::vector<int>{4, 5}));  // from the saved grid's shape
  EXPECT_EQ(m.spec.grid.margin_m, 0.0);
  EXPECT_EQ(m.spec.augmentation, pipeline::augmentation_config{});
  auto in_float = model_->spec.training;  // before version 6 every model trained in float
  in_float.precision = nn::training_precision::f32;
  in_float.calibration_fraction = 0.0;  // and before version 7 held nothing back
  in_float.calibration_stretches = 1;
  EXPECT_EQ(m.spec.training, in_float);
  // Only the fields added since version 1 may be missing from it: a version-1 file without its
  // features would otherwise load with today's defaults and compute the wrong features.
  auto no_features = j;
  no_features.erase("features");
  EXPECT_THAT([&] { load_model(resave(no_features, "v1-no-features.ckpt")); },
              testing::ThrowsMessage<error>(HasSubstr("section 'features' is missing")));
  auto no_rx = j;
  no_rx["data"].erase("num_rx");
  EXPECT_THAT([&] { load_model(resave(no_rx, "v1-no-rx.ckpt")); },
              testing::ThrowsMessage<error>(HasSubstr("field 'num_rx' is missing")));
  // Version 2 has no such leniency: a missing field is an error.
  j["version"] = 2;
  EXPECT_THAT([&] { load_model(resave(j, "v2-missing.ckpt")); },
              testing::ThrowsMessage<error>(HasSubstr("field 'counts' is missing")));
}

// Version 2 wrote no fingerprint version: its fingerprint is a version-1 one. Version 3 must
// say which.
TEST_F(checkpoint_test, older_metadata_has_version_1_fingerprints) {
  auto j = metadata();
  EXPECT_EQ(j["data"]["fingerprint_version"], io::fingerprint_version);
  j["version"] = 2;
  j["data"].erase("fingerprint_version");
  EXPECT_EQ(load_model(resave(j, "v2.ckpt")).fingerprint_version, 1);
  j["version"] = 3;
  EXPECT_THAT([&] { load_model(resave(j, "v3-missing.ckpt")); },
              testing::ThrowsMessage<error>(HasSubstr("field 'fingerprint_version' is missing")));
}

// Before version 4 the AP was its index in the training dataset: it is read as that index,
// which the dataset a model is used on resolves to the AP's name (io::ap_index).
TEST_F(checkpoint_test, version_3_metadata_names_the_ap_by_index) {
  auto j = metadata();
  j["version"] = 3;
  j["ap"] = 1;
  const auto m = load_model(resave(j, "v3.ckpt"));
  EXPECT_EQ(m.spec.input.ap, "1");
  const io::dataset_reader test(dir_ / "test.h5");
  const auto p = predict(m, test, 1);
  ASSERT_TRUE(p.receiver.has_value());
  EXPECT_EQ(*p.receiver, (receiver_id{.ap = "AP2", .tx = 0}));
  EXPECT_EQ(predict(*model_, test, 1).positions_est, p.positions_est);
  // Version 4 stores the name: an integer there is damage.
  j["version"] = 4;
  EXPECT_THAT([&] { load_model(resave(j, "v4-index.ckpt")); },
              testing::ThrowsMessage<error>(HasSubstr("field 'ap' has the wrong type (text)")));
}

TEST_F(checkpoint_test, bad_metadata_names_the_field) {
  auto j = metadata();
  j["training"]["epochs"] = 0;
  EXPECT_THAT([&] { load_model(resave(j, "epochs.ckpt")); },
              testing::ThrowsMessage<error>(HasSubstr("checkpoint metadata: training::epochs = 0; must be >= 1")));
  j = metadata();
  j["targets"]["outside"] = "clip";
  EXPECT_THAT([&] { load_model(resave(j, "outside.ckpt")); },
              testing::ThrowsMessage<error>(HasSubstr("targets: field 'outside': unknown")));
  // Numbers of the wrong kind are damage, not values: 0.7 is not TX 0, 2^32 is not 0, true is not 1.
  for (const auto& bad : std::vector<nlohmann::json>{0.7, 4294967296LL, true}) {
    j = metadata();
    j["tx"] = bad;
    EXPECT_THAT([&] { load_model(resave(j, "type.ckpt")); },
                testing::ThrowsMessage<error>(HasSubstr("field 'tx' = ")))
        << bad.dump();
  }
  j = metadata();
  j["report"]["num_train"] = -5;
  EXPECT_THAT([&] { load_model(resave(j, "neg.ckpt")); }, testing::ThrowsMessage<error>(HasSubstr("'num_train' = -5")));
  j = metadata();
  j["grid"]["num_dims"] = 0;  // once a division by zero
  EXPECT_THAT([&] { load_model(resave(j, "dims.ckpt")); }, testing::ThrowsMessage<error>(HasSubstr("grid num_dims = 0")));
  j = metadata();
  j["grid"]["shape"] = {3, 3};
  EXPECT_THAT([&] { load_model(resave(j, "shape.ckpt")); },
              testing::ThrowsMessage<error>(HasSubstr("grid shape [3, 3] does not match its 20 points")));
  j = metadata();
  j["version"] = "2";
  EXPECT_THAT([&] { load_model(resave(j, "vs.ckpt")); }, testing::ThrowsMessage<error>(HasSubstr("'version' is missing or not a number")));
  // A diverged epoch's loss is not finite: saved as null, read back as NaN.
  j = metadata();
  j["report"]["train_loss"][0] = nullptr;
  EXPECT_TRUE(std::isnan(load_model(resave(j, "nan-loss.ckpt")).report.epochs[0].train_loss));
  j = metadata();
  j["version"] = 9;
  EXPECT_THAT([&] { load_model(resave(j, "v9.ckpt")); },
              testing::ThrowsMessage<error>(HasSubstr("metadata version 9")));
}

}  // namespace
}  // namespace csipos::model
