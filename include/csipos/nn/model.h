// SPDX-License-Identifier: MIT
// The positioning networks of section III-B, behind a Torch-free interface (Torch types stay in
// src/nn): the probability-map net (six linear layers, ReLU after the first five, BatchNorm after
// linear 1 and 2, softmax over K grid points, BCE loss) and the coordinate-regression baseline
// (same trunk, D linear outputs, MSE loss).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

namespace csipos::nn {

enum class output_kind {
  /// Softmax over K grid points, trained with BCE against the target PMFs.
  probmap,
  /// D coordinates [m], trained with MSE against the positions.
  coords,
};

std::string to_string(output_kind kind);
output_kind output_kind_from_string(const std::string& name);
inline void parse(const std::string& name, output_kind& out) { out = output_kind_from_string(name); }

/// Architecture. Defaults: the measured sweep in docs/training.md.
struct network_config {
  output_kind output = output_kind::probmap;
  /// Widths of the five hidden layers (linear 1..5), each >= 1.
  std::vector<int> hidden{1024, 512, 512, 256, 256};

  bool operator==(const network_config&) const = default;
};

/// The field list of network_config (core/fields.h).
template <typename Visitor, typename Config>
  requires std::is_same_v<std::remove_const_t<Config>, network_config>
void visit_fields(Visitor& v, Config& c) {
  v.field("output", c.output, {.flag = "--output", .help = "probmap (probability map) or coords (coordinates)"});
  v.field("hidden", c.hidden,
          {.flag = "--hidden", .help = "the five hidden widths", .min = 1, .max = 65536, .min_count = 5, .max_count = 5});
}

/// Checks the configuration; throws csipos::error naming the field ("network_config::hidden ...").
void validate(const network_config& config);

/// The number format of training's matrix products. The weights (and so Adam's state), the loss
/// and BatchNorm's parameters and statistics stay in float either way; bf16 runs the linear
/// layers on bfloat16 copies of their inputs and weights (float accumulation), so the
/// activations between the layers are bfloat16 too - on lab-los as accurate as
/// float at 1.6x the speed where the CPU multiplies bfloat16 natively (docs/accuracy.md,
/// "Error per second"). Inference is always float.
enum class training_precision {
  /// bf16 where the CPU has native bfloat16 dot products (AVX512-BF16 or AMX-BF16), else f32.
  automatic,
  f32,
  bf16,
};

std::string to_string(training_precision precision);
training_precision training_precision_from_string(const std::string& name);
inline void parse(const std::string& name, training_precision& out) { out = training_precision_from_string(name); }
/// Whether this CPU multiplies bfloat16 natively; without it bf16 products are emulated and
/// slower than float.
bool cpu_has_native_bf16();
/// `automatic` made concrete for this CPU; f32 and bf16 as given.
training_precision resolve(training_precision precision);

/// Optimisation recipe (Adam, cosine-decayed learning rate, optional hold-out with early
/// stopping). Defaults: the measured best in docs/accuracy.md (lab-los, 16,000 rows): batch 128
/// at 1e-3 and every row trained gave 16.1 cm against 18.0 cm for the former batch 256 at 2e-3
/// with a 10 % hold-out, equal to the straightforward PyTorch peer's 16.0 cm.
struct training_config {
  /// Passes over the training rows, >= 1.
  int epochs = 30;
  /// Rows per step, >= 2 (BatchNorm needs a batch).
  int batch_size = 128;
  /// Peak learning rate of Adam, > 0; decays to lr * final_lr_fraction along a cosine.
  double learning_rate = 1e-3;
  double final_lr_fraction = 0.02;
  /// Decoupled weight decay (AdamW), >= 0.
  double weight_decay = 0.0;
  /// Share of the training rows held out for validation (early stopping keeps the best
  /// epoch), in [0, 0.5). 0 (default): every row trains and the last epoch is kept - the cosine
  /// schedule ends at a small step, and the held-out 10 % cost more than the selection won.
  double validation_fraction = 0.0;
  /// Share of the rows held back from training to calibrate the maps' covariance on
  /// (model/model.h, docs/fusion.md "Calibrated covariances"), in [0, 0.5). 0: none, every row
  /// trains. Read by model::train_model; the network itself trains on the rows it is given.
  double calibration_fraction = 0.1;
  /// Where they come from (model/held_back_rows.h), >= 0: the last rows of each of this many
  /// equal stretches of the training file, a campaign being stored in time order. 1: the
  /// file's tail; 0: one row of each stretch, as many stretches as rows held back (every 10th
  /// row at the default share: a hold-out dealt out of the survey, as some test sets are).
  int calibration_stretches = 20;
  /// Stop when the validation mean distance error has not improved for this many epochs
  /// (0: never stop early). The best epoch's weights are kept.
  int patience = 15;
  /// Seed of initialisation, shuffling and the validation split.
  std::uint64_t seed = 1;
  /// Number format of the matrix products (weights stay float).
  training_precision precision = training_precision::automatic;
  /// Intra-op threads for Torch, >= 1.
  int threads = 2;

  bool operator==(const training_config&) const = default;
};

/// The field list of training_config (core/fields.h): checkpoints, config.json, validation and
/// the `csipos train` / `csipos experiment` options all go through it.
template <typename Visitor, typename Config>
  requires std::is_same_v<std::remove_const_t<Config>, training_config>
void visit_fields(Visitor& v, Config& c) {
  v.field("epochs", c.epochs, {.flag = "--epochs", .help = "passes over the training rows", .min = 1});
  v.field("batch_size", c.batch_size, {.flag = "--batch", .help = "rows per step (BatchNorm needs >= 2)", .min = 2});
  v.field("learning_rate", c.learning_rate,
          {.flag = "--lr", .help = "peak learning rate of Adam (cosine decay)", .min = 0, .max = 1, .min_open = true});
  v.field("final_lr_fraction", c.final_lr_fraction,
          {.flag = "--final-lr-fraction", .help = "the cosine ends at lr times this", .min = 0, .max = 1, .min_open = true});
  v.field("weight_decay", c.weight_decay, {.flag = "--weight-decay", .help = "AdamW weight decay", .min = 0});
  v.field("validation_fraction", c.validation_fraction,
          {.flag = "--val-fraction", .help = "share of the rows held out for early stopping (0: every row trains)",
           .min = 0, .max = 0.5, .max_open = true});
  v.field("calibration_fraction", c.calibration_fraction,
          {.flag = "--calibration-fraction",
           .help = "share of the rows held back to calibrate the maps' covariance (0: none)", .min = 0, .max = 0.5,
           .max_open = true});
  v.field("calibration_stretches", c.calibration_stretches,
          {.flag = "--calibration-stretches",
           .help = "the held-back rows are the last of each of this many equal stretches of the file (1: its tail; 0: "
                   "one row of every stretch, an interleaved hold-out)",
           .min = 0});
  v.field("patience", c.patience, {.flag = "--patience", .help = "early-stopping patience in epochs (0: off)", .min = 0});
  v.field("seed", c.seed, {.flag = "--seed", .help = "seed of initialisation, shuffling and the split"});
  v.field("precision", c.precision,
          {.flag = "--precision",
           .help = "matrix products in training: auto (bf16 where the CPU multiplies bfloat16 natively, else f32), f32 or "
                   "bf16; weights stay float"});
  // Set from the command's --threads (default: every core).
  v.field("threads", c.threads, {.flag = nullptr, .help = "Torch intra-op threads", .min = 1});
}

/// Checks every field's range; throws csipos::error naming it ("training_config::epochs = 0; ...").
void validate(const training_config& config);

/// What happened in one epoch.
struct epoch_report {
  int epoch = 0;
  double train_loss = 0.0;
  double validation_mean_m = 0.0;
  double learning_rate = 0.0;
  double samples_per_s = 0.0;
};

/// The whole run.
struct training_report {
  std::vector<epoch_report> epochs;
  int best_epoch = 0;
  double best_validation_mean_m = 0.0;
  double elapsed_s = 0.0;
  std::size_t num_train = 0, num_validation = 0;
  /// The precision the products ran in: f32 or bf16, never automatic.
  training_precision precision = training_precision::f32;
};

/// Training data: features [N, F] with either target PMFs [N, K] (probmap) or positions [N, D]
/// (coords). Positions are always given: validation measures distance error with them. For
/// probmap models the grid [K, D] maps PMFs to positions (x_hat = G p).
struct training_data {
  std::size_t num_samples = 0;
  std::size_t num_features = 0;
  std::span<const float> features;
  std::span<const float> targets;   // probmap only: [N, K]
  std::span<const double> positions;  // [N, D]
  int num_dims = 2;
  /// Optional augmentation hook: called before every epoch with the training rows (indices
  /// into the N rows, validation rows excluded) to write their features afresh into
  /// `features` [rows, F]; unset, every epoch trains on `features` as given.
  std::function<void(int epoch, std::span<const std::int64_t> rows, std::span<float> features)> refresh;
};

class dense_network;       // csipos/nn/dense_network.h
struct dense_layer;
enum class weight_precision;

/// A trained (or freshly initialised) network with its input and output sizes.
class positioning_model {
 public:
  /// A new network with Glorot-uniform weights (zero biases) from `seed`.
  /// num_outputs: K for probmap, D for coords.
  positioning_model(const network_config& config, std::size_t num_features,
                    std::size_t num_outputs, std::span<const double> grid_points,
                    std::uint64_t seed);
  ~positioning_model();
  positioning_model(positioning_model&&) noexcept;
  positioning_model& operator=(positioning_model&&) noexcept;

  const network_config& config() const;
  std::size_t num_features() const;
  std::size_t num_outputs() const;

  /// Trains in place; `progress` is called after every epoch.
  training_report train(const training_data& data, const training_config& config,
                        const std::function<void(const epoch_report&)>& progress = {});

  /// Inference (evaluation mode): outputs [n, num_outputs] - PMFs or coordinates.
  void predict(std::span<const float> features, std::size_t n, std::span<float> outputs) const;

  /// The Torch-free inference form (BatchNorm folded; weights in `precision`), for fast
  /// batch-1 inference. Include csipos/nn/dense_network.h to use it.
  dense_network to_dense(weight_precision precision) const;
  /// The same six layers in float, BatchNorm folded: what a checkpoint stores as its inference
  /// form (model/checkpoint.h).
  std::vector<dense_layer> folded_layers() const;

  /// Number of trainable parameters.
  std::size_t num_parameters() const;

  /// Saves weights plus `metadata` (a JSON text with everything needed to use them) to one
  /// file, atomically.
  void save(const std::filesystem::path& path, const std::string& metadata) const;
  /// Loads a file written by save(); `metadata` receives its JSON text. Throws csipos::error
  /// when the file is not a csipos checkpoint or is damaged.
  static positioning_model load(const std::filesystem::path& path, std::string& metadata);
  /// The same as one LibTorch archive in memory (what a checkpoint file holds), and back;
  /// `name` names it in errors.
  std::vector<std::uint8_t> archive_bytes(const std::string& metadata) const;
  static positioning_model from_archive(std::span<const std::uint8_t> bytes, const std::string& name, std::string& metadata);

  struct impl;

 private:
  explicit positioning_model(std::unique_ptr<impl> state);
  std::unique_ptr<impl> impl_;
};

/// Numerically stable BCE between softmax(logits) and target PMFs, both [n, K]:
/// -mean over n and k of [p log q + (1 - p) log(1 - q)], with log q = log_softmax(logits) and
/// log(1 - q) = log(-expm1(log q)) (finite even for saturated logits). For tests and tools.
double bce_loss(std::span<const float> logits, std::span<const float> targets, std::size_t n,
                std::size_t k);

}  // namespace csipos::nn
