// SPDX-License-Identifier: MIT
// csipos.errors and csipos.summary: the distance-error metrics of section V-C (eval/metrics.h),
// as `csipos evaluate` reports them.
#include "bindings.h"
#include "csipos/eval/coverage.h"
#include "csipos/eval/metrics.h"

#include <fmt/ranges.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cmath>
#include <limits>
#include <optional>

namespace py = pybind11;

namespace csipos::python {
namespace {

std::vector<double> errors_of(const f64_array& estimates, const f64_array& truth) {
  if (estimates.ndim() != 2 || (estimates.shape(1) != 2 && estimates.shape(1) != 3) || shape_of(estimates) != shape_of(truth)) {
    throw py::value_error(fmt::format("estimates and truth: must both be [N, 2] or [N, 3], got ({}) and ({})", shape_text(estimates),
                                      shape_text(truth)));
  }
  return eval::distance_errors(std::span<const double>(estimates.data(), static_cast<std::size_t>(estimates.size())),
                               std::span<const double>(truth.data(), static_cast<std::size_t>(truth.size())), static_cast<int>(estimates.shape(1)));
}

// A true position is finite, and an estimate finite or NaN (an unusable row); an infinite one
// is no position (csipos evaluate refuses it). Shapes are checked first (errors_of).
void check_finite_inputs(const f64_array& estimates, const f64_array& truth) {
  for (py::ssize_t i = 0; i < truth.size(); ++i) {
    if (!std::isfinite(truth.data()[i])) {
      throw py::value_error(fmt::format("truth[{}, {}]: {}; true positions are finite", i / truth.shape(1), i % truth.shape(1),
                                        truth.data()[i]));
    }
  }
  for (py::ssize_t i = 0; i < estimates.size(); ++i) {
    if (std::isinf(estimates.data()[i])) {
      throw py::value_error(fmt::format("estimates[{}, {}]: {}; an estimate is finite, or NaN for an unusable row",
                                        i / estimates.shape(1), i % estimates.shape(1), estimates.data()[i]));
    }
  }
}

}  // namespace

void add_metrics(py::module_& m) {
  m.def("errors", [](const f64_array& estimates, const f64_array& truth) {
    const auto e = errors_of(estimates, truth);
    check_finite_inputs(estimates, truth);  // as summary: NaN estimates (unusable rows) give NaN
    return py::array_t<double>(static_cast<py::ssize_t>(e.size()), e.data());
  }, py::arg("estimates"), py::arg("truth"), "distance errors |estimate - truth| [m], [N], of positions [N, D]");
  m.def("summary", [](const f64_array& estimates, const f64_array& truth, const std::optional<f64_array>& variance) {
    auto e = errors_of(estimates, truth);  // shapes checked first
    check_finite_inputs(estimates, truth);
    if (variance && shape_of(*variance) != shape_of(estimates)) {
      throw py::value_error(fmt::format("variance: must be [N, D] like estimates ({}), got ({})", shape_text(estimates),
                                        shape_text(*variance)));
    }
    // The usable rows' estimates, truths and variances, for the coverage below. Only their
    // variances are checked: an unusable row (a NaN error) has a NaN variance too.
    std::vector<double> est, tru, var;
    if (variance) {
      const auto dims = static_cast<std::size_t>(estimates.shape(1));
      for (std::size_t i = 0; i < e.size(); ++i) {
        if (std::isnan(e[i])) continue;
        for (std::size_t a = 0; a < dims; ++a) {
          const double v = variance->data()[i * dims + a];
          if (eval::first_invalid_variance(std::span<const double>(&v, 1))) {
            throw py::value_error(fmt::format("variance[{}, {}]: {}; a variance is finite and >= 0", i, a, v));
          }
          est.push_back(estimates.data()[i * dims + a]);
          tru.push_back(truth.data()[i * dims + a]);
          var.push_back(v);
        }
      }
    }
    // A NaN estimate is an unusable row (Model.predict's, Locator's): left out and counted, as
    // csipos evaluate leaves out the rows predict could not use; sorting NaNs would give wrong
    // percentiles.
    const auto all = e.size();
    std::erase_if(e, [](double v) { return std::isnan(v); });
    const auto s = eval::summarise(e);
    py::dict d;
    d["n"] = s.n;
    d["unusable"] = all - e.size();
    // No rows, no error to state: NaN, not a perfect 0.
    const double none = std::numeric_limits<double>::quiet_NaN();
    d["mean_m"] = s.n > 0 ? s.mean_m : none;
    d["median_m"] = s.n > 0 ? s.median_m : none;
    d["p95_m"] = s.n > 0 ? s.p95_m : none;
    if (variance) {
      const auto c = eval::summarise_coverage(est, tru, var, static_cast<int>(estimates.shape(1)));
      py::dict cov;
      cov["nominal"] = py::make_tuple(eval::nominal_coverages[0], eval::nominal_coverages[1], eval::nominal_coverages[2]);
      cov["covered"] = s.n > 0 ? py::make_tuple(c.covered[0], c.covered[1], c.covered[2]) : py::make_tuple(none, none, none);
      cov["mean_log_likelihood"] = s.n > 0 ? c.mean_log_likelihood : none;
      cov["median_area_95"] = s.n > 0 ? c.median_area_95 : none;
      d["coverage"] = cov;
    }
    return d;
  }, py::arg("estimates"), py::arg("truth"), py::arg("variance") = py::none(),
        "{n, unusable, mean_m, median_m, p95_m} of the distance errors, as csipos evaluate reports them (percentiles as NumPy's "
        "linear); rows whose estimate is NaN are unusable: left out of n and counted. With the estimates' per-axis variance "
        "[N, D] [m^2], also coverage: {nominal (0.5, 0.9, 0.95), covered (the share of truths inside each nominal ellipse), "
        "mean_log_likelihood [nats], median_area_95 (of the 95 % ellipse, m^2 or m^3 in 3-D)}, as csipos evaluate");
}

}  // namespace csipos::python
