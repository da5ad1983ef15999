// SPDX-License-Identifier: MIT
#include "csipos/features/feature_config.h"

#include <fmt/format.h>

#include "csipos/core/error.h"

namespace csipos::features {

std::string to_string(feature_type type) {
  switch (type) {
    case feature_type::autocorr: return "autocorr";
    case feature_type::autocorr_freq: return "autocorr-freq";
    case feature_type::beamspace: return "beamspace";
  }
  return "?";
}

std::string to_string(delay_method method) { return method == delay_method::ls ? "ls" : "ifft"; }

feature_type feature_type_from_string(const std::string& name) {
  for (auto t : {feature_type::autocorr, feature_type::autocorr_freq, feature_type::beamspace}) {
    if (to_string(t) == name) return t;
  }
  raise("unknown feature type '{}'; must be autocorr, autocorr-freq or beamspace", name);
}

delay_method delay_method_from_string(const std::string& name) {
  if (name == "ls") return delay_method::ls;
  if (name == "ifft") return delay_method::ifft;
  raise("unknown delay transform '{}'; must be ls or ifft", name);
}

int resolved_num_taps(const feature_config& config, const ofdm_numerology& numerology) {
  return config.num_taps > 0 ? config.num_taps : numerology.cp_length;
}

std::string taps_hint(const feature_config& config, const ofdm_numerology& numerology) {
  if (config.num_taps > 0) return {};  // every feature type has taps; fixed ones cannot differ
  return fmt::format("; the delay taps follow the dataset's cp_length ({}): was the training data's another?",
                     numerology.cp_length);
}

void validate(const feature_config& c, const ofdm_numerology& n, int num_rx, int num_tx) {
  const int taps = resolved_num_taps(c, n);
  const int num_used = static_cast<int>(n.used_subcarriers.size());
  if (c.num_taps < 0 || taps < 1 || taps > num_used) {
    raise("feature_config::num_taps = {}; must be in [1, {}] (the trained tones), or 0 for the "
          "dataset's cp_length",
          c.num_taps, num_used);
  }
  if (c.first_tap < -n.num_subcarriers / 2 || c.first_tap > n.num_subcarriers / 2) {
    raise("feature_config::first_tap = {}; must be in [{}, {}]", c.first_tap,
          -n.num_subcarriers / 2, n.num_subcarriers / 2);
  }
  if (c.compact && c.type == feature_type::beamspace) {
    raise("feature_config::compact applies to autocorr and autocorr-freq, not beamspace");
  }
  if (c.type == feature_type::autocorr_freq && 2 * taps > n.num_subcarriers) {
    raise("feature_config::num_taps = {}; autocorr-freq needs 2 C <= W = {}", taps,
          n.num_subcarriers);
  }
  if (num_rx < 1 || num_tx < 1) raise("feature extraction needs >= 1 RX and TX antenna");
}

std::size_t features_per_tx(const feature_config& c, const ofdm_numerology& n, int num_rx) {
  const auto taps = static_cast<std::size_t>(resolved_num_taps(c, n));
  const auto rx = static_cast<std::size_t>(num_rx);
  if (c.type == feature_type::beamspace) return rx * taps;
  const std::size_t complex_lags = (2 * rx) * (2 * taps);
  return c.compact ? complex_lags : 2 * complex_lags;
}

}  // namespace csipos::features
