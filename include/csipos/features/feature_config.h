// SPDX-License-Identifier: MIT
// Which CSI features to compute (docs/features.md).
#pragma once

#include "csipos/core/ofdm_numerology.h"

#include <cstddef>
#include <string>
#include <type_traits>

namespace csipos::features {

/// Feature families.
enum class feature_type {
  /// The paper's: delay-domain taps, then the instantaneous 2-D autocorrelation over receive
  /// antennas and taps, Eq. (autocorrelation_features).
  autocorr,
  /// Beyond the paper: lag products over antennas per subcarrier first, then a DFT over
  /// subcarriers (docs/features.md); exactly invariant to any common timing offset.
  autocorr_freq,
  /// Conventional baseline: beamspace-delay magnitudes |F_MR T_m| (docs/features.md).
  beamspace,
};

/// How delay-domain taps are obtained from the trained tones (Eq. delay_estimation).
enum class delay_method {
  /// Least squares, t = pinv(D[Omega, Gamma]) h[Omega] (the paper's definition).
  ls,
  /// Inverse DFT of the zero-filled frequency vector, taps Gamma (the paper's cheaper remark).
  ifft,
};

std::string to_string(feature_type type);
std::string to_string(delay_method method);
/// Parse "autocorr", "autocorr-freq", "beamspace" / "ls", "ifft"; throw csipos::error otherwise.
feature_type feature_type_from_string(const std::string& name);
delay_method delay_method_from_string(const std::string& name);
/// The same, for field lists (core/fields.h).
inline void parse(const std::string& name, feature_type& out) { out = feature_type_from_string(name); }
inline void parse(const std::string& name, delay_method& out) { out = delay_method_from_string(name); }

/// Feature configuration. Validated against a dataset by validate().
struct feature_config {
  feature_type type = feature_type::autocorr;
  delay_method delay = delay_method::ls;
  /// Number of delay taps C (|Gamma|); 0 means the dataset's cp_length. In [1, |Omega_used|].
  int num_taps = 0;
  /// First tap of Gamma = {first_tap, ..., first_tap + C - 1} [samples]; may be negative to
  /// catch energy that a timing offset moved before 0. In [-W/2, W/2].
  int first_tap = 0;
  /// One vector per TX antenna f_m, each normalised on its own, instead of one per AP.
  bool per_tx = false;
  /// Keep only the non-redundant half of the Hermitian autocorrelation (autocorr types only).
  /// Entries that stand for a conjugate pair are scaled by sqrt(2), so the compact vector has
  /// the same norm and inner products as the full one.
  bool compact = false;

  bool operator==(const feature_config&) const = default;
};

/// The field list of feature_config (core/fields.h): the features file's attributes, the
/// checkpoint's "features" section and the `csipos features` / `csipos train` options. The
/// ranges that depend on the dataset are checked by validate() below.
template <typename Visitor, typename Config>
  requires std::is_same_v<std::remove_const_t<Config>, feature_config>
void visit_fields(Visitor& v, Config& c) {
  v.field("type", c.type,
          {.flag = "--features,--type", .help = "autocorr (paper), autocorr-freq (offset-invariant) or beamspace"});
  v.field("delay", c.delay, {.flag = "--delay", .help = "delay transform: ls (paper) or ifft"});
  v.field("num_taps", c.num_taps, {.flag = "--taps", .help = "delay taps C (0: the dataset's cp_length)", .min = 0});
  v.field("first_tap", c.first_tap, {.flag = "--first-tap", .help = "first tap of the delay window [samples]"});
  v.field("per_tx", c.per_tx, {.flag = "--per-tx", .help = "one vector per TX antenna, each normalised on its own"});
  v.field("compact", c.compact,
          {.flag = "--compact,!--full-features",
           .help = "the non-redundant half of the Hermitian autocorrelation (an isometry of the full one), or the full one"});
}

/// The tap count actually used: config.num_taps, or the dataset's C when 0.
int resolved_num_taps(const feature_config& config, const ofdm_numerology& numerology);
/// For a feature count that differs from a model's: "; the delay taps follow the dataset's
/// cp_length (16) ..." when the taps come from cp_length (num_taps 0),
/// else "" - another cp_length than the training data's is the likely cause.
std::string taps_hint(const feature_config& config, const ofdm_numerology& numerology);

/// Checks the configuration for a link with num_rx x num_tx antennas; throws csipos::error
/// naming the field, e.g. "feature_config::num_taps = 300; must be in [1, 242]".
void validate(const feature_config& config, const ofdm_numerology& numerology, int num_rx,
              int num_tx);

/// Reals per TX antenna (F_m) for the configuration; an AP's vector has MT of them.
std::size_t features_per_tx(const feature_config& config, const ofdm_numerology& numerology,
                            int num_rx);

}  // namespace csipos::features
