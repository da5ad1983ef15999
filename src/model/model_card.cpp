// SPDX-License-Identifier: MIT
// The Torch-free half of model.h: checking a model_spec, and whether a dataset fits a model.
#include "csipos/model/model.h"

#include "csipos/core/error.h"
#include "csipos/core/fields.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>

namespace csipos::model {

const eval::variance_calibration& stated_calibration(const model_card& m, stated_covariance covariance) {
  static const eval::variance_calibration identity;
  return covariance == stated_covariance::calibrated ? m.calibration : identity;
}

std::string to_string(stated_covariance covariance) { return covariance == stated_covariance::raw ? "raw" : "calibrated"; }

stated_covariance stated_covariance_from_string(const std::string& name) {
  if (name == "calibrated") return stated_covariance::calibrated;
  if (name == "raw") return stated_covariance::raw;
  raise("unknown covariance '{}'; must be calibrated or raw", name);
}

void validate(const model_spec& spec) {
  field_validator v("model_spec");
  visit_fields(v, spec);
}

void check_compatible(const model_card& m, const io::dataset_reader& reader) {
  check_compatible(m, reader.header(), reader.path().string());
}

void check_compatible(const model_card& m, const io::dataset_header& h, const std::string& file) {
  const auto& used = h.numerology.used_subcarriers;
  if (h.numerology.num_subcarriers != m.num_subcarriers || used.size() != m.used_subcarriers.size()) {
    raise("model was trained on W = {} with {} trained tones; '{}' has W = {} with {}", m.num_subcarriers,
          m.used_subcarriers.size(), file, h.numerology.num_subcarriers, used.size());
  }
  if (used != m.used_subcarriers) {  // as many tones, not the same ones: name the first that differs
    const auto at = static_cast<std::size_t>(std::mismatch(used.begin(), used.end(), m.used_subcarriers.begin()).first - used.begin());
    raise("model was trained on other tones than '{}' has (both {} of W = {}): its trained tone {} is subcarrier {}, the file's {}", file,
          used.size(), m.num_subcarriers, at, subcarrier_number(m.used_subcarriers[at], m.num_subcarriers),
          subcarrier_number(used[at], m.num_subcarriers));
  }
  if (std::abs(h.numerology.subcarrier_spacing_hz - m.subcarrier_spacing_hz) > 1.0) {
    raise("model was trained on tones {:g} kHz apart; '{}' has them {:g} kHz apart (VHT 312.5, HE 78.125: another bandwidth)",
          m.subcarrier_spacing_hz / 1e3, file, h.numerology.subcarrier_spacing_hz / 1e3);
  }
  if (m.spec.input.stacked() && static_cast<int>(h.aps.size()) != m.num_aps) {
    raise("model stacks {} APs; '{}' has {}", m.num_aps, file, h.aps.size());
  }
  const std::size_t b = pipeline::first_ap(m.spec.input, h, file);
  if (h.aps[b].num_rx != m.num_rx || h.aps[b].num_tx != m.num_tx) {
    raise("model expects {} RX x {} TX antennas at AP '{}'; '{}' has {} x {}", m.num_rx, m.num_tx, io::ap_name(h, b), file,
          h.aps[b].num_rx, h.aps[b].num_tx);
  }
  if (!m.grid.points.empty() && m.grid.num_dims != h.num_dims) {
    raise("model grid is {}-D; '{}' has {}-D positions", m.grid.num_dims, file, h.num_dims);
  }
}

void check_same_room(const model_card& m, const io::dataset_header& h, const std::string& file) {
  if (io::other_scenario(m.scenario, h.scenario)) {
    raise("model was trained on scenario '{}', '{}' is scenario '{}': another room, whose positions are in another frame",
          m.scenario, file, h.scenario);
  }
  if (io::other_area(m.area_min_m, m.area_max_m, h.area_min_m, h.area_max_m)) {
    raise("model was trained on the target area [{}] to [{}] m, '{}' has [{}] to [{}] m: another room or another frame",
          fmt::join(m.area_min_m, ", "), fmt::join(m.area_max_m, ", "), file, fmt::join(h.area_min_m, ", "),
          fmt::join(h.area_max_m, ", "));
  }
}

void check_same_room(const model_card& m, const io::dataset_reader& reader) {
  check_same_room(m, reader.header(), reader.path().string());
}

}  // namespace csipos::model
