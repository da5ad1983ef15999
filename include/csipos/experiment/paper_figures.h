// SPDX-License-Identifier: MIT
// The figures the paper states in its text for rows of its suites, so that the report can put
// each beside the row it measured. The paper's bar plots (Figs. 9-11 and "compare") give the
// other rows' errors only as bars, which its LaTeX source does not carry: those rows have none.
#pragma once

#include "csipos/experiment/method.h"

#include <optional>
#include <string>

namespace csipos::experiment {

struct paper_figure {
  /// Mean distance error the paper reports [cm].
  double mean_cm = 0.0;
  /// Where: e.g. "§V-D, fusion figure (d)".
  std::string where;
};

/// The paper's figure for `m`, when the paper states one for that row of that suite: the
/// two-AP, two-TX suite's 1 NN AP2 TX1 (11 cm), 1 NN on stacked features (4.9 cm) and 4 NN with
/// Gaussian conflation (3.7 cm), each on the paper's features and rules only.
std::optional<paper_figure> paper_figure_of(const method& m);

}  // namespace csipos::experiment
