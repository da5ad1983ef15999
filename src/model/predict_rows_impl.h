// SPDX-License-Identifier: MIT
// A trained network's outputs on feature rows as predictions: what `predict` makes of a test
// file's rows and `train_model` of the rows it held back. Internal to csipos::model_torch.
#pragma once

#include "csipos/model/model.h"

#include <cstdint>
#include <span>
#include <string>

namespace csipos::model {

/// Runs m's network on features [n, F] - the dataset rows `rows` [n] of `file` - into p's rows:
/// source_rows, positions_est and, for a probability-map model, its grid, the maps and their
/// raw per-axis variances (Eqs. expectedlocation, covariancematrix). Throws csipos::error naming
/// `file` and the dataset row when an output is not finite.
void predict_rows(const trained_model& m, std::span<const float> features, std::span<const std::int64_t> rows, int num_dims,
                  const std::string& file, io::prediction_file& p);

}  // namespace csipos::model
