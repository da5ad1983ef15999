// SPDX-License-Identifier: MIT
#include "csipos/pipeline/fusion_calibration_file.h"

#include "csipos/core/error.h"
#include "csipos/core/fields.h"
#include "csipos/core/names.h"
#include "csipos/io/text_file.h"

#include <nlohmann/json.hpp>

#include <fstream>
#include <iterator>

namespace csipos::pipeline {
namespace {

using json = nlohmann::ordered_json;
constexpr const char* format_name = "csipos-fusion-calibration";
constexpr int format_version = 1;

// A fitted calibration states each of the nominal levels.
void check_fitted(const eval::variance_calibration& c, const std::string& where) {
  field_validator check("calibration");
  visit_fields(check, c);
  const auto levels = eval::nominal_coverages.size();
  if (!c.fitted() || c.level_scales.size() != levels || c.raw_covered.size() != levels || c.gaussian_covered.size() != levels ||
      c.calibrated_covered.size() != levels) {
    raise("{}: the calibration is not fitted (num_rows {}, {} level scales; a fitted one has {} of each kind)", where, c.num_rows,
          c.level_scales.size(), levels);
  }
}

}  // namespace

void write_fusion_calibration_file(const std::filesystem::path& path, const fusion_calibration_file& f) {
  const auto& c = f.calibration;
  check_fitted(c.calibration, fmt::format("cannot write '{}'", path.string()));
  if (c.receivers.empty()) raise("cannot write '{}': the calibration names no receivers", path.string());
  json j;
  j["format"] = format_name;
  j["version"] = format_version;
  j["rule"] = fusion::to_string(c.rule);
  j["temperature"] = c.temperature;
  j["inputs_calibrated"] = c.inputs_calibrated;
  j["receivers"] = json::array();
  for (const auto& r : c.receivers) j["receivers"].push_back({{"ap", r.ap}, {"tx", tx_name(r.tx)}});
  j["source"] = f.source;
  j["source_fingerprint"] = f.source_fingerprint;
  json_field_writer writer(j["calibration"]);
  visit_fields(writer, c.calibration);
  io::write_text_file(path, j.dump(2) + "\n");
}

fusion_calibration_file read_fusion_calibration_file(const std::filesystem::path& path) {
  io::check_regular_input(path);
  const auto where = fmt::format("cannot read '{}'", path.string());
  std::ifstream in(path, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto j = json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) raise("{}: not a JSON object", where);
  if (!j.contains("format") || j["format"] != format_name) raise("{}: not a csipos fusion calibration (no \"format\": \"{}\")", where, format_name);
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"] != format_version) {
    raise("{}: fusion calibration version {} (this csipos reads version {})", where, j.value("version", json()).dump(), format_version);
  }
  fusion_calibration_file f;
  auto& c = f.calibration;
  const auto text_field = [&](const char* key) {
    if (!j.contains(key) || !j[key].is_string()) raise("{}: field '{}' is missing or not text", where, key);
    return j[key].get<std::string>();
  };
  try {
    c.rule = fusion::method_from_string(text_field("rule"));
  } catch (const error& e) {
    const std::string what = e.what();
    raise("{}", what.starts_with(where) ? what : fmt::format("{}: field 'rule': {}", where, what));
  }
  // NN fusion states its layer's own error covariance; no rule calibration is fitted for it.
  if (c.rule == fusion::method::nn_fusion) raise("{}: field 'rule' is 'nn'; NN fusion has no rule calibration", where);
  if (!j.contains("temperature") || !j["temperature"].is_number() || !(j["temperature"].get<double>() > 0)) {
    raise("{}: field 'temperature' is missing or not a positive number", where);
  }
  c.temperature = j["temperature"].get<double>();
  if (!j.contains("inputs_calibrated") || !j["inputs_calibrated"].is_boolean()) raise("{}: field 'inputs_calibrated' is missing or not true/false", where);
  c.inputs_calibrated = j["inputs_calibrated"].get<bool>();
  if (!j.contains("receivers") || !j["receivers"].is_array() || j["receivers"].empty()) raise("{}: field 'receivers' is missing or empty", where);
  for (const auto& r : j["receivers"]) {
    if (!r.is_object() || !r.contains("ap") || !r["ap"].is_string() || !r.contains("tx") || !r["tx"].is_string()) {
      raise("{}: a receiver is not {{\"ap\": NAME, \"tx\": \"0\".. or \"all\"}}: {}", where, r.dump());
    }
    receiver_id id{.ap = r["ap"].get<std::string>(), .tx = std::nullopt};
    if (!valid_name(id.ap)) raise("{}: receiver AP name '{}' is not 1..64 printable characters without '/', '+', '#'", where, id.ap);
    const auto tx = r["tx"].get<std::string>();
    if (tx != "all") {
      if (tx.empty() || tx.size() > 1 || tx[0] < '0' || tx[0] > '7') raise("{}: receiver of AP '{}' has tx '{}'; must be 0..7 or all", where, id.ap, tx);
      id.tx = tx[0] - '0';
    }
    c.receivers.push_back(std::move(id));
  }
  f.source = text_field("source");
  f.source_fingerprint = text_field("source_fingerprint");
  if (!j.contains("calibration") || !j["calibration"].is_object()) raise("{}: section 'calibration' is missing", where);
  json_field_reader reader(j["calibration"], where + ", calibration");
  try {
    visit_fields(reader, c.calibration);
    check_fitted(c.calibration, where);
  } catch (const error& e) {
    const std::string what = e.what();
    raise("{}", what.starts_with(where) ? what : fmt::format("{}: {}", where, what));
  }
  return f;
}

}  // namespace csipos::pipeline
