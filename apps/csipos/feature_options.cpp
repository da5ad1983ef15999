// SPDX-License-Identifier: MIT
// The feature options checked against a dataset, for the commands that extract features
// (features, train, experiment): said with the flags the user typed.
#include "commands.h"
#include "field_options.h"
#include "csipos/core/error.h"
#include "csipos/features/feature_config.h"
#include "csipos/io/dataset.h"

namespace csipos::app {

void check_features_fit(const features::feature_config& config, const io::dataset_header& header, const std::string& file) {
  try {
    features::validate(config, header.numerology, 1, 1);
  } catch (const error& e) {
    raise("{}: {}", file, with_flags(e.what(), config, "feature_config"));
  }
}

}  // namespace csipos::app
