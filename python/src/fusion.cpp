// SPDX-License-Identifier: MIT
// csipos.fuse: the paper's fusion rules (section IV) on NumPy arrays of B' maps per sample, the
// same function `csipos fuse` runs row by row (fusion/fuse.h).
#include "bindings.h"
#include "csipos/core/covariance_check.h"
#include "csipos/core/error.h"
#include "csipos/core/units.h"
#include "csipos/fusion/fuse.h"
#include "csipos/fusion/linear_fusion.h"
#include "csipos/grid/grid.h"
#include "csipos/io/fusion_weights_file.h"

#include <fmt/ranges.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <limits>
#include <cmath>
#include <optional>

namespace py = pybind11;

namespace csipos::python {
namespace {

void expect_shape(const py::array& a, const char* name, const std::vector<py::ssize_t>& shape) {
  if (shape_of(a) != shape) {
    throw py::value_error(fmt::format("{}: must have shape ({}), got ({})", name, fmt::join(shape, ", "), shape_text(a)));
  }
}

// The estimates as the service checks a report's (live/report_message.h), so what no network
// produces is refused rather than fused into a plausible number. A NaN mean marks an unusable
// row (Model.predict gives one): its estimate is not checked and the fused row is NaN.
void check_estimates(const f64_array& means, const std::optional<f64_array>& variances, const std::optional<f64_array>& covariances,
                     const std::optional<py::array_t<float, py::array::c_style>>& maps, std::size_t n, std::size_t b, std::size_t d,
                     std::size_t k) {
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t e = 0; e < b; ++e) {
      const std::size_t at = i * b + e;
      const double* mean = means.data() + at * d;
      if (std::any_of(mean, mean + d, [](double v) { return std::isnan(v); })) continue;
      if (!std::all_of(mean, mean + d, [](double v) { return std::isfinite(v); })) {
        throw py::value_error(fmt::format("means[{}, {}]: not finite (a NaN mean marks an unusable row; an infinite one is no estimate)", i, e));
      }
      if (!std::all_of(mean, mean + d, [](double v) { return std::abs(v) <= max_position_m; })) {
        throw py::value_error(fmt::format("means[{}, {}]: a coordinate beyond {:g} m (a unit error?): no position", i, e, max_position_m));
      }
      if (variances) {
        const double* v = variances->data() + at * d;
        // A variance computed as E[x^2] - E[x]^2 of a float32 map may come out a rounding below 0.
        const double rounding = moment_rounding_m2({mean, d});
        for (std::size_t j = 0; j < d; ++j) {
          if (!(v[j] >= -rounding) || !std::isfinite(v[j])) {
            throw py::value_error(fmt::format("variances[{}, {}, {}]: {}; a variance is finite and >= 0", i, e, j, v[j]));
          }
          if (v[j] > max_position_m * max_position_m) {
            throw py::value_error(fmt::format("variances[{}, {}, {}]: {:g} m^2, beyond ({:g} m)^2: no network's (a unit error?)", i, e, j,
                                              v[j], max_position_m));
          }
        }
      }
      if (covariances) {
        const std::span<const double> c(covariances->data() + at * d * d, d * d);
        if (!std::all_of(c.begin(), c.end(), [](double v) { return std::isfinite(v); })) {
          throw py::value_error(fmt::format("covariances[{}, {}]: not finite", i, e));
        }
        for (std::size_t j = 0; j < d; ++j) {
          if (c[j * d + j] > max_position_m * max_position_m) {
            throw py::value_error(fmt::format("covariances[{}, {}]: a variance of {:g} m^2, beyond ({:g} m)^2: no network's (a unit error?)",
                                              i, e, c[j * d + j], max_position_m));
          }
        }
        const double rounding = moment_rounding_m2({mean, d});  // of moments from a float32 map
        if (!symmetric(c, static_cast<int>(d), rounding)) throw py::value_error(fmt::format("covariances[{}, {}]: not symmetric", i, e));
        if (!positive_semidefinite(c, static_cast<int>(d), rounding)) {
          throw py::value_error(fmt::format("covariances[{}, {}]: not positive semi-definite: no covariance", i, e));
        }
      }
      if (maps) check_probability_map(maps->data() + at * k, k, fmt::format("maps[{}, {}", i, e));
    }
  }
}

py::dict fuse(const std::string& method_name, const f64_array& means, std::optional<f64_array> variances,
              std::optional<f64_array> covariances, std::optional<py::array> maps_in, std::optional<f64_array> grid_points,
              double temperature, std::optional<double> variance_floor, std::optional<std::string> weights) {
  const auto rule = fusion::method_from_string(method_name);
  const auto reads = fusion::reads(rule);
  fusion::fuse_context context;
  // NN fusion's trained layer and the grid it was trained on come from its file.
  std::optional<fusion::linear_fusion> layer;
  std::optional<f64_array> layer_grid;
  std::vector<double> layer_covariance;  // the fixes' covariance: the layer's error on its held-out rows
  if (reads.weights) {
    if (!weights) throw py::value_error("method 'nn' needs weights: the file csipos fuse --method nn --save-weights writes");
    auto [w, trained] = read_nn_layer(*weights);
    layer = std::move(trained);
    context.nn = &*layer;
    layer_covariance = w.residual_covariance;
    context.nn_covariance = layer_covariance;
    layer_grid = f64_array({static_cast<py::ssize_t>(w.num_grid_points()), static_cast<py::ssize_t>(w.num_dims)});
    std::copy(w.grid_points.begin(), w.grid_points.end(), layer_grid->mutable_data());
    if (grid_points && !py::module_::import("numpy").attr("array_equal")(*grid_points, *layer_grid).cast<bool>()) {
      throw py::value_error(fmt::format("grid: differs from the grid of the NN fusion layer '{}' (leave grid out to use the layer's)", *weights));
    }
    grid_points = layer_grid;
    // What the layer fixes, checked against it by name (the grid is the layer's, not an argument).
    if (means.ndim() == 3 && static_cast<std::size_t>(means.shape(1)) != layer->num_maps()) {
      throw py::value_error(fmt::format("means: the NN fusion layer '{}' fuses {} maps per sample, got B = {}", *weights, layer->num_maps(), means.shape(1)));
    }
    if (means.ndim() == 3 && means.shape(2) != w.num_dims) {
      throw py::value_error(fmt::format("means: the NN fusion layer '{}' is {}-D, got D = {}", *weights, w.num_dims, means.shape(2)));
    }
    if (maps_in && py::isinstance<py::array>(*maps_in) && maps_in->ndim() == 3 &&
        static_cast<std::size_t>(maps_in->shape(2)) != w.num_grid_points()) {
      throw py::value_error(fmt::format("maps: the NN fusion layer '{}' takes maps of {} grid points, got K = {}", *weights, w.num_grid_points(),
                                        maps_in->shape(2)));
    }
  } else if (weights) {
    throw py::value_error(fmt::format("weights is for method 'nn', not '{}'", method_name));
  }
  if (rule != fusion::method::probability_conflation && temperature != 1.0) {
    throw py::value_error(fmt::format("temperature tempers probability conflation: it is for method 'prob', not '{}'", method_name));
  }
  // What the rule does not read is refused, not ignored (as `csipos fuse` refuses options that do nothing).
  const bool floors_variances = rule == fusion::method::gaussian_conflation || rule == fusion::method::gaussian_conflation_full;
  if (variance_floor && !floors_variances) {
    throw py::value_error(fmt::format("variance_floor raises the variances Gaussian conflation divides by: it is for 'gauss' and 'gauss-full', not '{}'", method_name));
  }
  if (variances && !reads.variances) {
    throw py::value_error(fmt::format("variances: method '{}' does not read them (avg and gauss do; gauss-full takes covariances or the maps)", method_name));
  }
  if (maps_in && !fusion::reads_maps(rule)) {
    throw py::value_error(fmt::format("maps: method '{}' fuses the means and variances, not the maps (leave maps and grid out)", method_name));
  }
  if (grid_points && !maps_in && !reads.weights) {
    throw py::value_error(fmt::format("grid: is the maps' grid; method '{}' is given no maps", method_name));
  }
  context.conflation.temperature = temperature;
  context.variance_floor_m2 = variance_floor.value_or(fusion::default_variance_floor_m2);
  fusion::validate(context.conflation);
  if (!(context.variance_floor_m2 > 0.0) || !std::isfinite(context.variance_floor_m2)) {
    throw py::value_error(fmt::format("variance_floor: must be finite and > 0, got {}", context.variance_floor_m2));
  }
  if (means.ndim() != 3) throw py::value_error(fmt::format("means: must be [N, B, D], got {} dimensions", means.ndim()));
  const auto n = means.shape(0), b = means.shape(1), d = means.shape(2);
  if (b < 1 || (d != 2 && d != 3)) throw py::value_error(fmt::format("means: [N, B, D] needs B >= 1 and D = 2 or 3, got ({})", shape_text(means)));
  context.num_dims = static_cast<int>(d);
  // What the rule reads (fusion::reads), asked for by name.
  if (reads.variances && !variances && !covariances) {
    throw py::value_error(fmt::format("method '{}' needs variances [N, B, D] (or covariances [N, B, D, D])", method_name));
  }
  if (variances && covariances) throw py::value_error("give variances [N, B, D] or covariances [N, B, D, D], not both");
  // gauss-full reads the maps only to compute covariances it is not given.
  if (reads.covariances && !reads.maps && covariances && maps_in) {
    throw py::value_error(fmt::format("maps: method '{}' computes covariances from the maps when none are given; with covariances, leave maps "
                                      "and grid out", method_name));
  }
  if (variances) expect_shape(*variances, "variances", {n, b, d});
  if (covariances) expect_shape(*covariances, "covariances", {n, b, d, d});
  if (reads.maps && !maps_in) throw py::value_error(fmt::format("method '{}' fuses the maps: give maps [N, B, K] and grid [K, D]", method_name));
  if (reads.covariances && !covariances && (!maps_in || !grid_points)) {
    throw py::value_error(fmt::format("method '{}' needs covariances [N, B, D, D], or the maps [N, B, K] and grid [K, D] to compute them", method_name));
  }
  if (reads.grid && !grid_points) throw py::value_error(fmt::format("method '{}' needs the maps' grid [K, D]", method_name));
  grid::grid g;
  g.num_dims = static_cast<int>(d);
  py::ssize_t k = 0;
  std::optional<py::array_t<float, py::array::c_style>> maps;
  if (maps_in) {
    maps = exact_array<float>(*maps_in, "maps", "[N, B, K]");
    if (maps->ndim() != 3 || maps->shape(0) != n || maps->shape(1) != b) {
      throw py::value_error(fmt::format("maps: must have shape ({}, {}, K), got ({})", n, b, shape_text(*maps)));
    }
    k = maps->shape(2);
    if (!grid_points) throw py::value_error("maps need their grid [K, D]");
    expect_shape(*grid_points, "grid", {k, d});
    check_finite_points(grid_points->data(), static_cast<std::size_t>(k), static_cast<std::size_t>(d), "grid");
    g.points.assign(grid_points->data(), grid_points->data() + k * d);
    context.grid = &g;
  }
  const auto nu = static_cast<std::size_t>(n), bu = static_cast<std::size_t>(b), du = static_cast<std::size_t>(d), ku = static_cast<std::size_t>(k);
  check_estimates(means, variances, covariances, maps, nu, bu, du, ku);
  py::array_t<double> positions({n, d}), variance({n, d});
  py::array_t<double> covariance({n, d, d});
  const bool keeps_map = fusion::gives_map(rule);
  py::array_t<float> fused_maps(keeps_map ? std::vector<py::ssize_t>{n, k} : std::vector<py::ssize_t>{0, k});
  std::size_t floored = 0;
  {
    const py::gil_scoped_release unlocked;
    std::vector<fusion::estimate> estimates(bu);
    constexpr double nan = std::numeric_limits<double>::quiet_NaN();
    for (std::size_t i = 0; i < nu; ++i) {
      // A row with an unusable estimate is unusable fused, whatever the rule reads: prob, which
      // reads only the maps, would otherwise fuse the other networks' alone (Locator gives NaN).
      const double* row_means = means.data() + i * bu * du;
      if (std::any_of(row_means, row_means + bu * du, [](double v) { return std::isnan(v); })) {
        std::fill_n(positions.mutable_data() + i * du, du, nan);
        std::fill_n(covariance.mutable_data() + i * du * du, du * du, nan);
        std::fill_n(variance.mutable_data() + i * du, du, nan);
        if (keeps_map) std::fill_n(fused_maps.mutable_data() + i * ku, ku, std::numeric_limits<float>::quiet_NaN());
        continue;
      }
      for (std::size_t e = 0; e < bu; ++e) {
        auto& est = estimates[e];
        const std::size_t at = i * bu + e;
        std::copy_n(means.data() + at * du, du, est.mean.begin());
        if (covariances) {
          std::copy_n(covariances->data() + at * du * du, du * du, est.covariance.begin());
          est.full_covariance = true;
        } else {
          for (std::size_t j = 0; j < du; ++j) est.covariance[j * du + j] = variances ? variances->data()[at * du + j] : 0.0;
        }
        if (maps) est.map = std::span<const float>(maps->data() + at * ku, ku);
      }
      const auto fused = fusion::fuse(rule, estimates, context,
                                      keeps_map ? std::span<float>(fused_maps.mutable_data() + i * ku, ku) : std::span<float>());
      std::copy_n(fused.position.begin(), du, positions.mutable_data() + i * du);
      std::copy_n(fused.covariance.begin(), du * du, covariance.mutable_data() + i * du * du);
      fusion::diagonal(fused, context.num_dims, std::span<double>(variance.mutable_data() + i * du, du));
      floored += fused.floored;
    }
  }
  py::dict out;
  out["positions"] = positions;
  out["variance"] = variance;
  out["covariance"] = covariance;
  if (keeps_map) {
    out["maps"] = fused_maps;
    out["floored"] = floored;
  }
  return out;
}

}  // namespace

void add_fusion(py::module_& m) {
  m.def("fuse", &fuse, py::arg("method"), py::arg("means"), py::kw_only(), py::arg("variances") = py::none(),
        py::arg("covariances") = py::none(), py::arg("maps") = py::none(), py::arg("grid") = py::none(), py::arg("temperature") = 1.0,
        py::arg("variance_floor") = py::none(), py::arg("weights") = py::none(),
        R"(Fuses B' estimates per sample with one of the paper's rules (section IV), as `csipos fuse` does.

method: "avg" (averaging), "gauss" (Gaussian conflation), "prob" (probability conflation of the
        maps), "gauss-full" (Gaussian conflation with each map's full covariance; beyond the paper)
        or "nn" (NN fusion's trained layer: weights, the file `csipos fuse --method nn
        --save-weights` writes; its grid is the layer's, its maps in the layer's slot order).
means: [N, B, D] each map's expected location [m] (Eq. expectedlocation); variances: [N, B, D]
        per-axis variances [m^2] (avg, gauss), or covariances: [N, B, D, D] full ones (gauss-full;
        their diagonal serves avg and gauss); maps: float32 [N, B, K], C-contiguous, on grid [K, D]
        [m] (prob; gauss-full computes the covariances from them when none are given).
        temperature: prob's T (1: the paper's); variance_floor [m^2]: gauss and gauss-full raise
        smaller variances to it (default 1e-6). What the rule does not read (maps for avg, a floor
        for prob) is refused.

Returns a dict: positions [N, D], variance [N, D] and covariance [N, D, D] (diagonal for avg, gauss
and prob); with prob also the fused maps [N, K] and "floored", the samples whose maps were
disjoint (decided by the floor rule).)");
}

}  // namespace csipos::python
