// SPDX-License-Identifier: MIT
#include "csipos/model/checkpoint.h"

#include "csipos/core/error.h"
#include "csipos/core/fields.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <optional>

namespace csipos::model {

using json = nlohmann::ordered_json;

namespace {

// An index field: null (or -1, as earlier checkpoints wrote it) for "every one".
std::optional<int> optional_index(const json& v) {
  if (v.is_null() || v.get<int>() == -1) return std::nullopt;
  return v.get<int>();
}

json spec_to_json(const trained_model& m) {
  const auto& s = m.spec;
  json j;
  j["format"] = "csipos-model";
  j["version"] = 1;
  j["features"] = {{"type", features::to_string(s.input.features.type)},
                   {"delay", features::to_string(s.input.features.delay)},
                   {"num_taps", s.input.features.num_taps},
                   {"first_tap", s.input.features.first_tap},
                   {"per_tx", s.input.features.per_tx},
                   {"compact", s.input.features.compact}};
  // Stacked APs / every TX antenna: null (earlier checkpoints wrote -1, still read).
  j["ap"] = s.input.ap ? json(*s.input.ap) : json(nullptr);
  j["tx"] = s.input.tx ? json(*s.input.tx) : json(nullptr);
  j["network"] = {{"output", nn::to_string(s.network.output)}, {"hidden", s.network.hidden}};
  json_field_writer training(j["training"]);
  nn::visit_fields(training, s.training);
  json_field_writer augmentation(j["augmentation"]);
  pipeline::visit_fields(augmentation, s.augmentation);
  j["grid"] = {{"num_dims", m.grid.num_dims}, {"points", m.grid.points}, {"shape", m.grid.shape},
               {"origin_m", m.grid.origin_m}, {"spacing_m", m.grid.spacing_m}, {"file", s.grid.file}};
  j["targets"] = {{"epsilon_m", s.targets.epsilon_m}, {"outside", grid::to_string(s.targets.outside)},
                  {"inside", m.target_counts.inside}, {"projected", m.target_counts.projected},
                  {"rejected", m.target_counts.rejected}};
  j["data"] = {{"num_subcarriers", m.num_subcarriers}, {"used_subcarriers", m.used_subcarriers},
               {"num_rx", m.num_rx}, {"num_tx", m.num_tx}, {"num_aps", m.num_aps},
               {"fingerprint", m.dataset_fingerprint}};
  // No validation rows (--val-fraction 0): no validation error, null in JSON.
  const json best_validation = std::isfinite(m.report.best_validation_mean_m) ? json(m.report.best_validation_mean_m) : json(nullptr);
  j["report"] = {{"best_epoch", m.report.best_epoch}, {"best_validation_mean_m", best_validation},
                 {"epochs_run", m.report.epochs.size()}, {"train_s", m.report.elapsed_s},
                 {"num_train", m.report.num_train}, {"num_validation", m.report.num_validation}};
  return j;
}

}  // namespace

void save_model(const trained_model& m, const std::filesystem::path& path) {
  m.model.save(path, spec_to_json(m).dump());
}

trained_model load_model(const std::filesystem::path& path) {
  std::string text;
  auto model = nn::positioning_model::load(path, text);
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception&) {
    raise("cannot read '{}': checkpoint metadata is not valid JSON", path.string());
  }
  try {
    if (j.value("format", "") != "csipos-model") raise("cannot read '{}': not a csipos model", path.string());
    if (j.value("version", 0) != 1) {
      raise("cannot read '{}': checkpoint metadata version {} (this csipos reads version 1)", path.string(),
            j.value("version", 0));
    }
    model_spec s;
    const auto& f = j.at("features");
    s.input.features.type = features::feature_type_from_string(f.at("type"));
    s.input.features.delay = features::delay_method_from_string(f.at("delay"));
    s.input.features.num_taps = f.at("num_taps");
    s.input.features.first_tap = f.at("first_tap");
    s.input.features.per_tx = f.at("per_tx");
    s.input.features.compact = f.at("compact");
    s.input.ap = optional_index(j.at("ap"));
    s.input.tx = optional_index(j.at("tx"));
    s.network.output = nn::output_kind_from_string(j.at("network").at("output"));
    s.network.hidden = j.at("network").at("hidden").get<std::vector<int>>();
    const auto where = fmt::format("cannot read '{}': checkpoint metadata", path.string());
    json_field_reader training(j.at("training"), where + ", training");
    nn::visit_fields(training, s.training);
    if (j.contains("augmentation")) {  // checkpoints before augmentation existed have none
      json_field_reader augmentation(j.at("augmentation"), where + ", augmentation");
      pipeline::visit_fields(augmentation, s.augmentation);
    }
    const auto& gj = j.at("grid");
    grid::grid g;
    g.num_dims = gj.at("num_dims");
    g.points = gj.at("points").get<std::vector<double>>();
    g.shape = gj.at("shape").get<std::vector<int>>();
    g.origin_m = gj.at("origin_m").get<std::vector<double>>();
    g.spacing_m = gj.at("spacing_m").get<std::vector<double>>();
    s.grid.file = gj.at("file");
    if (g.is_regular()) s.grid.counts = g.shape;
    s.targets.epsilon_m = j.at("targets").at("epsilon_m");
    s.targets.outside = grid::outside_policy_from_string(j.at("targets").at("outside"));
    const auto& d = j.at("data");
    trained_model m{.spec = s,
                    .grid = g,
                    .model = std::move(model),
                    .num_subcarriers = d.at("num_subcarriers"),
                    .num_rx = d.at("num_rx"),
                    .num_tx = d.at("num_tx"),
                    .num_aps = d.at("num_aps"),
                    .used_subcarriers = d.at("used_subcarriers").get<std::vector<int>>(),
                    .dataset_fingerprint = d.at("fingerprint"),
                    .report = {},
                    .target_counts = {}};
    m.report.best_epoch = j.at("report").at("best_epoch");
    const auto& best_validation = j.at("report").at("best_validation_mean_m");
    m.report.best_validation_mean_m = best_validation.is_null() ? std::nan("") : best_validation.get<double>();
    m.report.elapsed_s = j.at("report").at("train_s");
    m.report.num_train = j.at("report").at("num_train");
    m.report.num_validation = j.at("report").at("num_validation");
    const auto& tj = j.at("targets");
    m.target_counts = {tj.at("inside"), tj.at("projected"), tj.at("rejected")};
    if (s.network.output == nn::output_kind::probmap && g.size() != m.model.num_outputs()) {
      raise("cannot read '{}': grid has {} points but the network {} outputs", path.string(), g.size(),
            m.model.num_outputs());
    }
    return m;
  } catch (const json::exception& e) {
    raise("cannot read '{}': checkpoint metadata is incomplete ({})", path.string(), e.what());
  }
}

}  // namespace csipos::model
