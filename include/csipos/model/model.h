// SPDX-License-Identifier: MIT
// One positioning model end to end: what defines it (the receivers and features it reads, the
// network, the recipe, the grid and targets), training it on a dataset, and applying it to a
// test dataset. model_spec, model_card and the checks are Torch-free (csipos::model);
// trained_model, train_model and predict run LibTorch (csipos::model_torch). Used by
// `csipos train/predict`, the experiment runner and the deployed locator.
#pragma once

#include "csipos/eval/variance_calibration.h"
#include "csipos/grid/grid.h"
#include "csipos/grid/targets.h"
#include "csipos/io/dataset.h"
#include "csipos/io/prediction_file.h"
#include "csipos/nn/model.h"
#include "csipos/pipeline/augmentation.h"
#include "csipos/pipeline/feature_stream.h"
#include "csipos/pipeline/grid_spec.h"

#include <functional>
#include <string>
#include <type_traits>
#include <vector>

namespace csipos::model {

/// Everything that defines a model. Defaults: the measured recipe (docs/accuracy.md), which
/// `csipos train` starts from - the first AP, every TX antenna, the offset-invariant autocorr-freq
/// features in their compact half; the paper's autocorr features are `--features autocorr`.
struct model_spec {
  /// The receivers (AP, TX antenna, or stacked) and the features computed from them.
  pipeline::feature_selection input{
      .features = {.type = features::feature_type::autocorr_freq, .compact = true}, .ap = "0", .tx = std::nullopt};
  nn::network_config network;
  nn::training_config training;
  pipeline::grid_spec grid;
  grid::target_config targets;
  /// Fresh impairment draws on the training rows before every epoch (beyond the paper).
  pipeline::augmentation_config augmentation;

  bool operator==(const model_spec&) const = default;
};

/// The field list of model_spec (core/fields.h): the checkpoint's metadata and the
/// `csipos train` options. The selection's fields stand at the top level, each other part in
/// its own section.
template <typename Visitor, typename Config>
  requires std::is_same_v<std::remove_const_t<Config>, model_spec>
void visit_fields(Visitor& v, Config& c) {
  pipeline::visit_fields(v, c.input);
  v.section("network", c.network);
  v.section("training", c.training);
  v.section("grid", c.grid);
  v.section("targets", c.targets);
  v.section("augmentation", c.augmentation);
}

/// Checks every field's range; throws csipos::error naming the section and field
/// ("training::epochs = 0; must be >= 1").
void validate(const model_spec& spec);

/// What a trained model is, apart from its weights: what defines it, its grid, the data it was
/// trained on and how the training went. Torch-free: the checkpoint's metadata
/// (model/checkpoint.h), shared by the trainable model (trained_model, LibTorch) and the deployed
/// one (inference_model, model/inference_model.h).
struct model_card {
  model_spec spec;
  grid::grid grid;  // empty points for coordinate models
  /// Structural signature of the training data: predicting on data that differs is an error.
  int num_subcarriers = 0, num_rx = 0, num_tx = 0, num_aps = 0;
  std::vector<int> used_subcarriers;
  /// The tones' spacing [Hz]: VHT's 312.5 kHz or HE's 78.125 kHz (HE20 and VHT80 both have
  /// W = 256 and the same tone indices, 4x apart in frequency). And the carrier [Hz] (0: not
  /// recorded, checkpoints before metadata version 5).
  double subcarrier_spacing_hz = 312.5e3;
  double carrier_hz = 0.0;
  /// Identity of the training dataset (file name, rows, hash of its positions), and the version
  /// of that hash (io::dataset_fingerprint).
  std::string dataset_fingerprint;
  int fingerprint_version = io::fingerprint_version;
  /// The room it was trained in: the dataset's scenario name and target area (empty when the
  /// dataset has none). Positions are in that room's frame.
  std::string scenario;
  std::vector<double> area_min_m, area_max_m;
  nn::training_report report;
  grid::target_counts target_counts;
  /// The covariance calibration (probmap models): fitted after training on the rows held back
  /// from it (training::calibration_fraction and _stretches). predict, the locator and the
  /// agent state calibration.variance_scale times each map's covariance.
  eval::variance_calibration calibration;
  /// The dataset rows held back, as half-open ranges {first0, end0, first1, end1, ...}
  /// (held_back_rows.h row_ranges); empty: none held back. A range may hold rows that had no
  /// usable features: those were not among them.
  std::vector<std::int64_t> calibration_rows;
};

/// A model with its LibTorch network: what trains, and what a checkpoint stores.
struct trained_model : model_card {
  nn::positioning_model model;
  /// The raw predictions on the held-back rows the calibration was fitted on (not saved): what
  /// the experiment calibrates each fusion rule and fits NN fusion's layer on.
  io::prediction_file held_back;
};

/// Trains a model on `reader`; `progress` gets every epoch. The model's spec names its AP by
/// the dataset's name for it (pipeline::named_selection).
trained_model train_model(const io::dataset_reader& reader, const model_spec& spec,
                          const std::function<void(const nn::epoch_report&)>& progress = {});

/// Checks that `reader` fits the model (same OFDM grid, antennas, APs); throws csipos::error
/// naming the mismatch, e.g. "model expects 4 RX x 2 TX antennas at AP 'AP1'; 'test.h5' has 3 x 2".
void check_compatible(const model_card& m, const io::dataset_reader& reader);
/// The same for a header (Python's rows); `file` names it in the message.
void check_compatible(const model_card& m, const io::dataset_header& header, const std::string& file);

/// Checks that `reader` is the room the model was trained in: the same scenario name and
/// target area where both datasets record them. Throws csipos::error naming both otherwise.
void check_same_room(const model_card& m, const io::dataset_reader& reader);
/// The same for a header (Python's rows); `file` names it in the message.
void check_same_room(const model_card& m, const io::dataset_header& header, const std::string& file);

/// Which covariance a prediction states.
enum class stated_covariance {
  /// The map's own times the model's calibration (its identity for models without one).
  calibrated,
  /// The map's own, Eq. (covariancematrix).
  raw,
};

/// The calibration a prediction in `covariance` applies to m's maps: m's own, or the identity.
const eval::variance_calibration& stated_calibration(const model_card& m, stated_covariance covariance);

/// "calibrated" or "raw".
std::string to_string(stated_covariance covariance);
stated_covariance stated_covariance_from_string(const std::string& name);

/// Predictions for every usable row of `reader` (PMFs, positions, per-axis variance).
io::prediction_file predict(const trained_model& m, const io::dataset_reader& reader, int threads,
                            stated_covariance covariance = stated_covariance::calibrated);
/// Predictions for the rows m held back from training (calibration_rows) of `reader`, its
/// training dataset under any name: the rows `csipos fuse --save-calibration` calibrates a
/// fusion rule on. Throws csipos::error when m held none back or `reader` is another dataset.
io::prediction_file predict_held_back(const trained_model& m, const io::dataset_reader& reader, int threads,
                                      stated_covariance covariance = stated_covariance::calibrated);

}  // namespace csipos::model
