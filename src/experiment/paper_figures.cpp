// SPDX-License-Identifier: MIT
#include "csipos/experiment/paper_figures.h"

namespace csipos::experiment {

std::optional<paper_figure> paper_figure_of(const method& m) {
  // The fusion figure's caption (§V-D, "Visualization of Probability Fusion"), the two-AP LoS
  // living room with both TX antennas.
  if (m.suite != suite::multi_point_multi_antenna || beyond_paper(m) || m.output != nn::output_kind::probmap) return std::nullopt;
  switch (m.what) {
    case method::kind::single_network: {
      const auto& in = m.inputs.front();
      if (in.ap == "AP2" && in.tx == 0) return paper_figure{11.0, "§V-D, fusion figure (b)"};
      return std::nullopt;
    }
    case method::kind::stacked_network: return paper_figure{4.9, "§V-D, fusion figure (c)"};
    case method::kind::fused:
      if (m.inputs.size() == 4 && m.rule == fusion::method::gaussian_conflation) return paper_figure{3.7, "§V-D, fusion figure (d)"};
      return std::nullopt;
  }
  return std::nullopt;
}

}  // namespace csipos::experiment
