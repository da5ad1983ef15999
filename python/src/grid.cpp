// SPDX-License-Identifier: MIT
// csipos.Grid and csipos.targets: the grid of a probability map (Eqs. expectedlocation,
// covariancematrix) and the training targets on it (grid/targets.h), on NumPy arrays.
#include "bindings.h"
#include "csipos/core/error.h"
#include "csipos/core/probability_map_check.h"
#include "csipos/grid/grid.h"
#include "csipos/grid/targets.h"

#include <fmt/ranges.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cmath>

namespace py = pybind11;

namespace csipos::python {
namespace {

using f32_array = py::array_t<float, py::array::c_style>;

// Positions [N, D] of the grid's dimension.
std::size_t rows_of(const f64_array& a, const char* name, int d) {
  if (a.ndim() != 2 || a.shape(1) != d) {
    throw py::value_error(fmt::format("{}: must be [N, {}], got ({})", name, d, shape_text(a)));
  }
  return static_cast<std::size_t>(a.shape(0));
}

// Maps [N, K] on g, float32, read in place.
f32_array maps_on(const grid::grid& g, const py::array& maps_in, const char* name) {
  auto maps = exact_array<float>(maps_in, name, "[N, K]");
  if (maps.ndim() != 2 || maps.shape(1) != static_cast<py::ssize_t>(g.size())) {
    throw py::value_error(fmt::format("{}: must be [N, {}] (the grid's K), got ({})", name, g.size(), shape_text(maps)));
  }
  return maps;
}

py::tuple moments(const grid::grid& g, const py::array& maps_in) {
  const auto maps = maps_on(g, maps_in, "maps");
  const auto n = maps.shape(0), d = static_cast<py::ssize_t>(g.num_dims);
  const std::size_t k = g.size(), du = static_cast<std::size_t>(d);
  // Moments of something that is no map (a negative cell, NaN) would be a negative variance.
  for (py::ssize_t i = 0; i < n; ++i) check_probability_map(maps.data() + static_cast<std::size_t>(i) * k, k, fmt::format("maps[{}", i));
  py::array_t<double> mean({n, d}), covariance({n, d, d});
  {
    const py::gil_scoped_release unlocked;
    for (py::ssize_t i = 0; i < n; ++i) {
      grid::mean_and_covariance(g, std::span<const float>(maps.data() + static_cast<std::size_t>(i) * k, k),
                                std::span<double>(mean.mutable_data() + i * d, du), std::span<double>(covariance.mutable_data() + i * d * d, du * du));
    }
  }
  return py::make_tuple(mean, covariance);
}

py::tuple targets(const f64_array& positions, const grid::grid& g, double epsilon_m, const std::string& outside) {
  const std::size_t n = rows_of(positions, "positions", g.num_dims);
  grid::target_config config{.epsilon_m = epsilon_m, .outside = grid::outside_policy_from_string(outside)};
  if (!(epsilon_m >= 0) || !std::isfinite(epsilon_m)) raise("epsilon = {}; must be finite and >= 0", epsilon_m);
  for (std::size_t i = 0; i < n * static_cast<std::size_t>(g.num_dims); ++i) {
    if (!std::isfinite(positions.data()[i])) {
      throw py::value_error(fmt::format("positions[{}]: {} is not a position (every coordinate must be finite)", i / static_cast<std::size_t>(g.num_dims),
                                        positions.data()[i]));
    }
  }
  py::array_t<float> pmfs({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(g.size())});
  py::array_t<bool> kept(static_cast<py::ssize_t>(n));
  grid::target_counts counts;
  {
    const py::gil_scoped_release unlocked;
    const grid::target_builder builder(g, config);
    counts = builder.targets(std::span<const double>(positions.data(), n * static_cast<std::size_t>(g.num_dims)),
                             std::span<float>(pmfs.mutable_data(), n * g.size()),
                             std::span<std::uint8_t>(reinterpret_cast<std::uint8_t*>(kept.mutable_data()), n));
  }
  py::dict c;
  c["inside"] = counts.inside;
  c["projected"] = counts.projected;
  c["rejected"] = counts.rejected;
  return py::make_tuple(pmfs, kept, c);
}

}  // namespace

void check_probability_map(const float* p, std::size_t k, const std::string& where) {
  const auto problem = probability_map_problem(std::span<const float>(p, k));
  if (problem.what == map_problem::kind::bad_entry) {
    throw py::value_error(fmt::format("{}, {}]: {}; probabilities are finite and >= 0", where, problem.cell, p[problem.cell]));
  }
  if (problem.what == map_problem::kind::bad_sum) {
    throw py::value_error(fmt::format("{}]: sums to {:.6g}; a probability map sums to 1", where, problem.sum));
  }
}

void check_finite_points(const double* points, std::size_t k, std::size_t d, const char* name) {
  for (std::size_t i = 0; i < k * d; ++i) {
    if (!std::isfinite(points[i])) throw py::value_error(fmt::format("{}[{}]: {} is not a grid point (every coordinate must be finite)", name, i / d, points[i]));
  }
}

void add_grid(py::module_& m) {
  py::class_<grid::grid>(m, "Grid", R"(The grid G [K, D] of a probability map (metres).

Grid.regular(min, max, counts): counts[d] points along axis d, corners on the box [min, max];
Grid.over(positions, counts, margin=0): regular, over the bounding box of positions [N, D] grown
by margin [m] per side - how csipos train makes its grid from training positions without a
target area (with one, Grid.regular over the area); Grid(points): irregular, from points [K, D].)")
      .def(py::init([](const f64_array& points) {
             if (points.ndim() != 2 || (points.shape(1) != 2 && points.shape(1) != 3)) {
               throw py::value_error(fmt::format("points: must be [K, 2] or [K, 3], got ({})", shape_text(points)));
             }
             return grid::make_irregular_grid(std::vector<double>(points.data(), points.data() + points.size()), static_cast<int>(points.shape(1)));
           }),
           py::arg("points"))
      .def_static("regular", [](std::vector<double> min_m, std::vector<double> max_m, std::vector<int> counts) {
        if (min_m.size() != max_m.size() || min_m.size() != counts.size()) {
          throw py::value_error(fmt::format("min, max and counts must have one entry per axis, got {}, {} and {}", min_m.size(), max_m.size(), counts.size()));
        }
        return grid::make_regular_grid(min_m, max_m, counts);
      }, py::arg("min"), py::arg("max"), py::arg("counts"))
      .def_static("over", [](const f64_array& positions, std::vector<int> counts, double margin_m) {
        if (positions.ndim() != 2) throw py::value_error(fmt::format("positions: must be [N, D], got {} dimensions", positions.ndim()));
        const auto d = static_cast<int>(positions.shape(1));
        if (counts.size() == 1) counts.assign(static_cast<std::size_t>(d), counts[0]);
        rows_of(positions, "positions", d);
        return grid::regular_grid_over(std::span<const double>(positions.data(), static_cast<std::size_t>(positions.size())), d, counts, margin_m);
      }, py::arg("positions"), py::arg("counts"), py::arg("margin") = 0.0)
      .def_static("_stored", [](const f64_array& points, std::vector<int> shape, std::vector<double> origin_m, std::vector<double> spacing_m) {
        // A grid exactly as a file stores it (csipos.Model.grid): the points as saved, its
        // regular structure with them, nothing recomputed.
        if (points.ndim() != 2 || (points.shape(1) != 2 && points.shape(1) != 3)) {
          throw py::value_error(fmt::format("points: must be [K, 2] or [K, 3], got ({})", shape_text(points)));
        }
        const auto d = static_cast<int>(points.shape(1));
        auto g = grid::make_irregular_grid(std::vector<double>(points.data(), points.data() + points.size()), d);
        if (!shape.empty()) {
          const auto axes = static_cast<std::size_t>(d);
          if (shape.size() != axes || origin_m.size() != axes || spacing_m.size() != axes) throw py::value_error("shape, origin and spacing: one entry per axis");
          std::size_t count = 1;
          for (int k : shape) count *= static_cast<std::size_t>(std::max(k, 0));
          if (count != g.size()) throw py::value_error(fmt::format("shape {}: {} points, the grid has {}", fmt::join(shape, " x "), count, g.size()));
          g.shape = std::move(shape);
          g.origin_m = std::move(origin_m);
          g.spacing_m = std::move(spacing_m);
        }
        return g;
      }, py::arg("points"), py::arg("shape"), py::arg("origin_m"), py::arg("spacing_m"))
      .def_property_readonly("points", [](const grid::grid& g) {
        // A read-only view of the grid's own points, kept alive by the Grid.
        py::array_t<double> a({static_cast<py::ssize_t>(g.size()), static_cast<py::ssize_t>(g.num_dims)}, g.points.data(), py::cast(g));
        py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
        return a;
      }, "points [K, D] [m] (read-only, no copy)")
      .def_property_readonly("num_dims", [](const grid::grid& g) { return g.num_dims; })
      .def_property_readonly("shape", [](const grid::grid& g) { return g.shape; }, "points per axis (regular grids; [] otherwise)")
      .def_property_readonly("origin_m", [](const grid::grid& g) { return g.origin_m; }, "the first point [m] (regular grids; [] otherwise)")
      .def_property_readonly("spacing_m", [](const grid::grid& g) { return g.spacing_m; }, "the spacing per axis [m] (regular grids; [] otherwise)")
      .def("__len__", &grid::grid::size)
      .def("moments", &moments, py::arg("maps"),
           "(mean [N, D] [m], covariance [N, D, D] [m^2]) of probability maps float32 [N, K] (Eqs. expectedlocation, covariancematrix)")
      .def("__repr__", [](const grid::grid& g) {
        return g.is_regular() ? fmt::format("csipos.Grid(regular {}, {} points)", fmt::join(g.shape, " x "), g.size())
                              : fmt::format("csipos.Grid(irregular, {} points)", g.size());
      });
  m.def("targets", &targets, py::arg("positions"), py::arg("grid"), py::kw_only(), py::arg("epsilon") = 0.0, py::arg("outside") = "project",
        R"(Training targets on `grid` for positions [N, D] [m], as csipos train makes them (grid/targets.h).

epsilon: allowed |G p - x| [m]; outside: "project" (onto the grid's hull) or "reject".
Returns (pmfs float32 [N, K], kept bool [N], counts {"inside", "projected", "rejected"}); a
rejected row is all zero.)");
}

}  // namespace csipos::python
