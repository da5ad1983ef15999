// SPDX-License-Identifier: MIT
#include "checkpoint_metadata_impl.h"

#include "csipos/core/error.h"
#include "csipos/core/fields.h"

#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

namespace csipos::model {

using json = nlohmann::ordered_json;

namespace {

// Version 2: the whole model_spec through its field list (grid counts and margin, every
// feature option) and the training room; version 1 files are read with the fields they lack at
// their defaults. Version 3: the data section records its fingerprint's version
// (io::dataset_fingerprint); older files have version 1 fingerprints. Version 4: "ap" is the
// AP's name (core/receiver_id.h); older files hold its index, read as that index's text, which
// io::ap_index resolves against the dataset the model is used on. Version 6: training's
// precision, asked ("training") and used ("report"); older models trained in float. Version 7:
// the covariance calibration and its held-back rows ("calibration"); older models held none
// back and state their maps' raw covariance. Version 8: the held-back rows as ranges ("rows",
// held from stretches of the file); version 7 held back the file's tail from "first_row" on.
constexpr int metadata_version = 8;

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
  v.field("subcarrier_spacing_hz", m.subcarrier_spacing_hz, {});
  v.field("carrier_hz", m.carrier_hz, {});
  v.field("num_rx", m.num_rx, {});
  v.field("num_tx", m.num_tx, {});
  v.field("num_aps", m.num_aps, {});
  v.field("fingerprint", m.dataset_fingerprint, {});
  v.field("fingerprint_version", m.fingerprint_version, {});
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
  /// The loss curve; null where an epoch's loss was not finite (JSON has no NaN).
  std::vector<std::optional<double>> train_loss;
  std::vector<double> learning_rate;
  nn::training_precision precision = nn::training_precision::f32;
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
  v.field("precision", r.precision, {});
}

saved_report to_saved(const nn::training_report& r) {
  saved_report s{.best_epoch = r.best_epoch,
                 .best_validation_mean_m = std::nullopt,
                 .train_s = r.elapsed_s,
                 .num_train = r.num_train,
                 .num_validation = r.num_validation,
                 .train_loss = {},
                 .learning_rate = {},
                 .precision = r.precision};
  if (std::isfinite(r.best_validation_mean_m)) s.best_validation_mean_m = r.best_validation_mean_m;
  for (const auto& e : r.epochs) {
    s.train_loss.push_back(std::isfinite(e.train_loss) ? std::optional<double>(e.train_loss) : std::nullopt);
    s.learning_rate.push_back(std::isfinite(e.learning_rate) ? e.learning_rate : 0.0);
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
  r.precision = s.precision;
  for (std::size_t i = 0; i < s.train_loss.size(); ++i) {
    r.epochs.push_back({.epoch = static_cast<int>(i) + 1,
                        .train_loss = s.train_loss[i].value_or(std::nan("")),
                        .validation_mean_m = std::nan(""),  // per-epoch validation is not saved
                        .learning_rate = i < s.learning_rate.size() ? s.learning_rate[i] : std::nan(""),
                        .samples_per_s = std::nan("")});
  }
  return r;
}

// Version 1 metadata brought to version 2: exactly the fields added since, at the values a
// version-1 model had; every field version 1 wrote stays required.
void upgrade_version_1(json& j) {
  for (const char* key : {"ap", "tx"}) {  // -1 stood for "every AP / TX antenna"
    if (j.contains(key) && j[key].is_number_integer() && j[key].get<int>() == -1) j[key] = nullptr;
  }
  auto& g = j["grid"];
  if (!g.contains("counts")) {
    const bool regular = g.contains("shape") && g["shape"].is_array() && !g["shape"].empty();
    g["counts"] = regular ? g["shape"] : json(pipeline::grid_spec{}.counts);
  }
  if (!g.contains("margin_m")) g["margin_m"] = 0.0;  // not saved by version 1: unknown, and the grid itself is saved
  if (!j.contains("augmentation")) {
    const pipeline::augmentation_config off;
    json_field_writer writer(j["augmentation"]);
    visit_fields(writer, off);
  }
  auto& d = j["data"];
  if (!d.contains("scenario")) d["scenario"] = "";
  if (!d.contains("area_min_m")) d["area_min_m"] = json::array();
  if (!d.contains("area_max_m")) d["area_max_m"] = json::array();
  auto& r = j["report"];
  if (!r.contains("train_loss")) r["train_loss"] = json::array();
  if (!r.contains("learning_rate")) r["learning_rate"] = json::array();
}

// The "calibration" section: which rows were held back and what was fitted on them.
template <typename Visitor, typename Model>
void visit_calibration_fields(Visitor& v, Model& m) {
  v.field("rows", m.calibration_rows, {.help = "held-back dataset rows as [first, end) ranges, flat"});
  visit_fields(v, m.calibration);
}

// The saved grid is consistent: D in [1, 3], whole points, a regular grid's shape matching.
void check_grid(const grid::grid& g, nn::output_kind output, const std::string& where) {
  if (output != nn::output_kind::probmap && g.points.empty()) return;  // coordinate models have none
  if (g.num_dims < 1 || g.num_dims > 3) raise("{}: grid num_dims = {}; must be in [1, 3]", where, g.num_dims);
  const auto d = static_cast<std::size_t>(g.num_dims);
  if (g.points.empty() || g.points.size() % d != 0) {
    raise("{}: grid has {} coordinates, not a whole number of {}-D points", where, g.points.size(), d);
  }
  for (const double x : g.points) {
    if (!std::isfinite(x)) raise("{}: grid has a non-finite coordinate", where);
  }
  if (!g.shape.empty()) {
    std::size_t cells = 1;
    for (const int n : g.shape) cells *= static_cast<std::size_t>(std::max(n, 0));
    if (g.shape.size() != d || cells != g.points.size() / d || g.origin_m.size() != d || g.spacing_m.size() != d) {
      raise("{}: grid shape [{}] does not match its {} points", where, fmt::join(g.shape, ", "), g.points.size() / d);
    }
    for (std::size_t a = 0; a < d; ++a) {
      if (g.shape[a] < 2 || !(g.spacing_m[a] > 0) || !std::isfinite(g.spacing_m[a]) || !std::isfinite(g.origin_m[a])) {
        raise("{}: grid axis {} has {} points spaced {} m; a regular grid needs >= 2 points and a finite spacing > 0", where,
              a, g.shape[a], g.spacing_m[a]);
      }
    }
  }
}

json metadata_json(const model_card& m) {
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
  json_field_writer calibration_writer(j["calibration"]);
  visit_calibration_fields(calibration_writer, m);
  return j;
}

}  // namespace

std::string metadata_text(const model_card& m) { return metadata_json(m).dump(); }

model_card card_from_metadata(const std::string& text, const std::filesystem::path& path, std::size_t num_outputs) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception&) {
    raise("cannot read '{}': checkpoint metadata is not valid JSON", path.string());
  }
  const auto where = fmt::format("cannot read '{}': checkpoint metadata", path.string());
  if (!j.is_object() || !j.contains("format") || j["format"] != "csipos-model") {
    raise("cannot read '{}': not a csipos model", path.string());
  }
  if (!j.contains("version") || !j["version"].is_number_integer()) raise("{}: 'version' is missing or not a number", where);
  const auto version = j["version"].get<std::int64_t>();
  if (version < 1 || version > metadata_version) {
    raise("cannot read '{}': checkpoint metadata version {} (this csipos reads versions 1 to {})", path.string(), version,
          metadata_version);
  }
  for (const char* key : {"grid", "targets", "data", "report"}) {
    if (!j.contains(key) || !j[key].is_object()) raise("{}: section '{}' is missing", where, key);
  }
  if (version == 1) upgrade_version_1(j);
  if (version < 3) j["data"]["fingerprint_version"] = 1;
  if (version < 4 && j.contains("ap") && j["ap"].is_number_integer()) j["ap"] = std::to_string(j["ap"].get<std::int64_t>());
  if (version < 5) {  // VHT only before HE came: its spacing; the carrier was not recorded
    j["data"]["subcarrier_spacing_hz"] = 312.5e3;
    j["data"]["carrier_hz"] = 0.0;
  }
  if (version < 6) {
    j["report"]["precision"] = "f32";
    if (j.contains("training") && j["training"].is_object()) j["training"]["precision"] = "f32";
  }
  if (version < 7) {
    if (j.contains("training") && j["training"].is_object()) j["training"]["calibration_fraction"] = 0.0;
    const model_card uncalibrated;
    json_field_writer writer(j["calibration"]);
    visit_calibration_fields(writer, uncalibrated);
  }
  if (version < 8 && j.contains("training") && j["training"].is_object()) j["training"]["calibration_stretches"] = 1;
  if (version == 7 && j.contains("calibration") && j["calibration"].is_object()) {  // the tail from first_row on
    auto& c = j["calibration"];
    if (!c.contains("first_row") || !c["first_row"].is_number_integer() || c["first_row"].get<std::int64_t>() < -1) {
      raise("{}, calibration: field 'first_row' is missing or not a row number >= -1", where);
    }
    const auto first = c["first_row"].get<std::int64_t>();
    c["rows"] = first < 0 ? json::array() : json::array({first, std::numeric_limits<std::int64_t>::max()});
    c.erase("first_row");
  }
  if (!j.contains("calibration") || !j["calibration"].is_object()) raise("{}: section 'calibration' is missing", where);
  model_card m;
  json_field_reader reader(j, where);
  visit_fields(reader, m.spec);
  json_field_reader grid_reader(j["grid"], where + ", grid");
  visit_grid_fields(grid_reader, m.grid);
  check_grid(m.grid, m.spec.network.output, where);
  json_field_reader count_reader(j["targets"], where + ", targets");
  visit_target_count_fields(count_reader, m.target_counts);
  json_field_reader data_reader(j["data"], where + ", data");
  visit_data_fields(data_reader, m);
  saved_report report;
  json_field_reader report_reader(j["report"], where + ", report");
  visit_report_fields(report_reader, report);
  m.report = from_saved(report);
  json_field_reader calibration_reader(j["calibration"], where + ", calibration");
  visit_calibration_fields(calibration_reader, m);
  try {
    field_validator check("calibration");
    visit_calibration_fields(check, m);
    const auto& rows = m.calibration_rows;
    if (rows.size() % 2 != 0) raise("calibration::rows has {} numbers; [first, end) ranges come in pairs", rows.size());
    for (std::size_t i = 0; i < rows.size(); ++i) {
      if (rows[i] < 0 || (i > 0 && rows[i] < rows[i - 1]) || (i % 2 == 1 && rows[i] == rows[i - 1])) {
        raise("calibration::rows[{}] = {}; the rows must be ascending, non-empty [first, end) ranges of row numbers", i, rows[i]);
      }
    }
    const auto& c = m.calibration;
    const auto levels = eval::nominal_coverages.size();
    if (c.fitted() && (c.level_scales.size() != levels || c.raw_covered.size() != levels || c.gaussian_covered.size() != levels ||
                       c.calibrated_covered.size() != levels)) {
      raise("calibration fitted on {} rows must have {} level scales and shares of each kind", c.num_rows, levels);
    }
    validate(m.spec);
  } catch (const error& e) {
    raise("{}: {}", where, e.what());
  }
  if (m.spec.network.output == nn::output_kind::probmap && m.grid.size() != num_outputs) {
    raise("cannot read '{}': grid has {} points but the network {} outputs", path.string(), m.grid.size(), num_outputs);
  }
  return m;
}

}  // namespace csipos::model
