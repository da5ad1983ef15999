// SPDX-License-Identifier: MIT
#include "csipos/experiment/method.h"

#include "csipos/core/error.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>

namespace csipos::experiment {

std::string to_string(suite s) {
  switch (s) {
    case suite::multi_antenna: return "multi-antenna";
    case suite::multi_point: return "multi-point";
    case suite::multi_point_multi_antenna: return "multi-point-multi-antenna";
    case suite::compare: return "compare";
    case suite::grid_sweep: return "grid-sweep";
  }
  return "?";
}

suite suite_from_string(const std::string& name) {
  std::vector<std::string> names;
  for (const auto s : all_suites) {
    if (to_string(s) == name) return s;
    names.push_back(to_string(s));
  }
  raise("unknown suite '{}'; must be one of {}, or paper", name, fmt::join(names, ", "));
}

bool offset_invariant(const method& m) {
  return !m.inputs.empty() && m.inputs.front().features.type == features::feature_type::autocorr_freq;
}

bool beyond_paper(const method& m) {
  return offset_invariant(m) || m.temperature != 1.0 || m.refine != 1 || m.tracked ||
         m.rule == fusion::method::gaussian_conflation_full;
}

std::string network_label(const pipeline::feature_selection& in) {
  if (in.stacked()) return "1 NN, stacked features";
  return in.tx ? fmt::format("1 NN, {} TX{}", *in.ap, *in.tx + 1) : fmt::format("1 NN, {}", *in.ap);
}

std::string label(const method& m, int num_dims) {
  std::string out;
  const auto& in = m.inputs.front();
  if (m.suite == suite::compare) {
    out = fmt::format("{} features, {}", in.features.type == features::feature_type::beamspace ? "conventional" : "our",
                      m.output == nn::output_kind::probmap ? "probability map" : "coordinates");
  } else if (m.suite == suite::grid_sweep) {
    out = fmt::format("K = {} ({} points)", m.grid_count, static_cast<int>(std::pow(m.grid_count, num_dims)));
  } else {
    switch (m.what) {
      case method::kind::single_network: out = network_label(in); break;
      case method::kind::stacked_network: out = "1 NN, stacked features"; break;
      case method::kind::fused:
        out = fmt::format("{} NN, {}", m.inputs.size(), fusion::paper_label(m.rule.value()));
        if (m.temperature != 1.0) out += fmt::format(", tempered T = {:g}", m.temperature);
        if (m.refine != 1) out += fmt::format(", maps refined x{}", m.refine);
        break;
    }
  }
  if (m.tracked) out += " + tracking";
  if (offset_invariant(m)) out += " [offset-invariant features]";
  return out;
}

}  // namespace csipos::experiment
