// SPDX-License-Identifier: MIT
#include "csipos/fusion/method.h"

#include "csipos/core/error.h"

namespace csipos::fusion {

std::string to_string(method m) {
  switch (m) {
    case method::averaging: return "avg";
    case method::probability_conflation: return "prob";
    case method::gaussian_conflation: return "gauss";
    case method::nn_fusion: return "nn";
    case method::gaussian_conflation_full: return "gauss-full";
  }
  return "?";
}

method method_from_string(const std::string& name) {
  if (name == "avg") return method::averaging;
  if (name == "prob") return method::probability_conflation;
  if (name == "gauss") return method::gaussian_conflation;
  if (name == "nn") return method::nn_fusion;
  if (name == "gauss-full") return method::gaussian_conflation_full;
  raise("unknown fusion method '{}'; must be avg, prob, gauss, gauss-full or nn", name);
}

std::string paper_label(method m) {
  switch (m) {
    case method::averaging: return "averaging";
    case method::probability_conflation: return "prob. conflation";
    case method::gaussian_conflation: return "Gaussian conflation";
    case method::nn_fusion: return "NN fusion";
    case method::gaussian_conflation_full: return "Gaussian conflation (full cov.)";
  }
  return "?";
}

rule_inputs reads(method m) {
  switch (m) {
    case method::averaging: return {.variances = true};
    case method::gaussian_conflation: return {.variances = true};
    case method::gaussian_conflation_full: return {.covariances = true};
    case method::probability_conflation: return {.maps = true, .grid = true};
    case method::nn_fusion: return {.maps = true, .weights = true};
  }
  return {};
}

bool reads_maps(method m) {
  const auto r = reads(m);
  return r.maps || r.grid || r.covariances;
}

bool weighs_evidence(method m) { return m != method::averaging && m != method::nn_fusion; }

bool weighs_by_covariance(method m) { return m == method::gaussian_conflation || m == method::gaussian_conflation_full; }

bool gives_map(method m) { return m == method::probability_conflation; }

}  // namespace csipos::fusion
