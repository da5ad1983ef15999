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

// Version 2: the whole model_spec through its field list (grid counts and margin, every
// feature option) and the training room; version 1 files are read with the fields they lack at
// their defaults.
constexpr int metadata_version = 2;

// The grid itself, saved beside its spec in the "grid" section: an irregular grid's points
// cannot be rebuilt from the spec once the grid file is gone.
template <typename Visitor, typename Grid>
void visit_grid_fields(Visitor& v, Grid& g) {
  v.field("num_dims", g.num_dims, {});
  v.field("points", g.points, {});
  v.field("shape", g.shape, {});
  v.field("origin_m", g.origin_m, {});
  v.field("spacing_m", g.spacing_m, {});
}

// How the training positions related to the grid, in the "targets" section.
template <typename Visitor, typename Counts>
void visit_target_count_fields(Visitor& v, Counts& c) {
  v.field("inside", c.inside, {});
  v.field("projected", c.projected, {});
  v.field("rejected", c.rejected, {});
}

// The "data" section: the shape of the training data, which prediction checks.
template <typename Visitor, typename Model>
void visit_data_fields(Visitor& v, Model& m) {
  v.field("num_subcarriers", m.num_subcarriers, {});
  v.field("used_subcarriers", m.used_subcarriers, {});
  v.field("num_rx", m.num_rx, {});
  v.field("num_tx", m.num_tx, {});
  v.field("num_aps", m.num_aps, {});
  v.field("fingerprint", m.dataset_fingerprint, {});
  v.field("scenario", m.scenario, {});
  v.field("area_min_m", m.area_min_m, {});
  v.field("area_max_m", m.area_max_m, {});
}

// The "report" section as saved: the per-epoch curve as lists, no validation error as null.
struct saved_report {
  int best_epoch = 0;
  std::optional<double> best_validation_mean_m;
  double train_s = 0.0;
  std::size_t num_train = 0, num_validation = 0;
  std::vector<double> train_loss, learning_rate;
};

template <typename Visitor, typename Report>
void visit_report_fields(Visitor& v, Report& r) {
  v.field("best_epoch", r.best_epoch, {});
  v.field("best_validation_mean_m", r.best_validation_mean_m, {});
  v.field("train_s", r.train_s, {});
  v.field("num_train", r.num_train, {});
  v.field("num_validation", r.num_validation, {});
  v.field("train_loss", r.train_loss, {});
  v.field("learning_rate", r.learning_rate, {});
}

saved_report to_saved(const nn::training_report& r) {
  saved_report s{.best_epoch = r.best_epoch,
                 .best_validation_mean_m = std::nullopt,
                 .train_s = r.elapsed_s,
                 .num_train = r.num_train,
                 .num_validation = r.num_validation,
                 .train_loss = {},
                 .learning_rate = {}};
  if (std::isfinite(r.best_validation_mean_m)) s.best_validation_mean_m = r.best_validation_mean_m;
  for (const auto& e : r.epochs) {
    s.train_loss.push_back(e.train_loss);
    s.learning_rate.push_back(e.learning_rate);
  }
  return s;
}

nn::training_report from_saved(const saved_report& s) {
  nn::training_report r;
  r.best_epoch = s.best_epoch;
  r.best_validation_mean_m = s.best_validation_mean_m.value_or(std::nan(""));
  r.elapsed_s = s.train_s;
  r.num_train = s.num_train;
  r.num_validation = s.num_validation;
  for (std::size_t i = 0; i < s.train_loss.size(); ++i) {
    r.epochs.push_back({.epoch = static_cast<int>(i) + 1,
                        .train_loss = s.train_loss[i],
                        .validation_mean_m = std::nan(""),  // per-epoch validation is not saved
                        .learning_rate = i < s.learning_rate.size() ? s.learning_rate[i] : std::nan(""),
                        .samples_per_s = std::nan("")});
  }
  return r;
}

json metadata_json(const trained_model& m) {
  json j;
  j["format"] = "csipos-model";
  j["version"] = metadata_version;
  json_field_writer writer(j);
  visit_fields(writer, m.spec);
  json_field_writer grid_writer(j["grid"]);
  visit_grid_fields(grid_writer, m.grid);
  json_field_writer count_writer(j["targets"]);
  visit_target_count_fields(count_writer, m.target_counts);
  json_field_writer data_writer(j["data"]);
  visit_data_fields(data_writer, m);
  json_field_writer report_writer(j["report"]);
  const saved_report report = to_saved(m.report);
  visit_report_fields(report_writer, report);
  return j;
}

}  // namespace

void save_model(const trained_model& m, const std::filesystem::path& path) {
  m.model.save(path, metadata_json(m).dump());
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
  const auto where = fmt::format("cannot read '{}': checkpoint metadata", path.string());
  if (!j.is_object() || j.value("format", "") != "csipos-model") raise("cannot read '{}': not a csipos model", path.string());
  const int version = j.value("version", 0);
  if (version != 1 && version != metadata_version) {
    raise("cannot read '{}': checkpoint metadata version {} (this csipos reads versions 1 and {})", path.string(), version,
          metadata_version);
  }
  const bool keep_missing = version == 1;
  if (keep_missing) {  // version 1 wrote -1 for "every AP / TX antenna"
    for (const char* key : {"ap", "tx"}) {
      if (j.contains(key) && j[key].is_number() && j[key].get<int>() == -1) j[key] = nullptr;
    }
  }
  for (const char* key : {"grid", "targets", "data", "report"}) {
    if (!j.contains(key) || !j[key].is_object()) raise("{}: section '{}' is missing", where, key);
  }
  trained_model m{.spec = {},
                  .grid = {},
                  .model = std::move(model),
                  .used_subcarriers = {},
                  .dataset_fingerprint = {},
                  .scenario = {},
                  .area_min_m = {},
                  .area_max_m = {},
                  .report = {},
                  .target_counts = {}};
  json_field_reader reader(j, where, keep_missing);
  visit_fields(reader, m.spec);
  json_field_reader grid_reader(j["grid"], where + ", grid");
  visit_grid_fields(grid_reader, m.grid);
  if (keep_missing && !j["grid"].contains("counts") && m.grid.is_regular()) m.spec.grid.counts = m.grid.shape;
  json_field_reader count_reader(j["targets"], where + ", targets");
  visit_target_count_fields(count_reader, m.target_counts);
  json_field_reader data_reader(j["data"], where + ", data", keep_missing);
  visit_data_fields(data_reader, m);
  saved_report report;
  json_field_reader report_reader(j["report"], where + ", report", keep_missing);
  visit_report_fields(report_reader, report);
  m.report = from_saved(report);
  try {
    validate(m.spec);
  } catch (const error& e) {
    raise("{}: {}", where, e.what());
  }
  if (m.spec.network.output == nn::output_kind::probmap && m.grid.size() != m.model.num_outputs()) {
    raise("cannot read '{}': grid has {} points but the network {} outputs", path.string(), m.grid.size(),
          m.model.num_outputs());
  }
  return m;
}

}  // namespace csipos::model
