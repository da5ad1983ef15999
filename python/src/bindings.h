// SPDX-License-Identifier: MIT
// The pieces of the `csipos` Python module, one concept per file (python/src/*.cpp), each
// adding its functions to the module.
#pragma once

#include "csipos/core/error.h"
#include "csipos/fusion/linear_fusion.h"
#include "csipos/io/dataset.h"
#include "csipos/io/fusion_weights_file.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace csipos::python {

/// csipos::error reaches Python as ValueError with the library's one-line message (each
/// extension module registers it for its own copy of the type).
inline void register_error_translator() {
  pybind11::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const error& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
}

/// NN fusion's trained layer from the file `csipos fuse --method nn --save-weights` writes: the
/// file's contents (slots, grid, ...; its weights moved into the layer) and the layer.
inline std::pair<io::fusion_weights_file, fusion::linear_fusion> read_nn_layer(const std::string& path) {
  auto w = io::read_fusion_weights_file(path);
  auto layer = fusion::linear_fusion::from_weights(std::move(w.weights), w.num_dims, w.slots.size(), w.num_grid_points());
  return {std::move(w), std::move(layer)};
}

/// Small float64 inputs (moments, positions, grids): converted when given otherwise.
using f64_array = pybind11::array_t<double, pybind11::array::c_style | pybind11::array::forcecast>;

/// The dimensions of `a`, and as errors print them: "70, 4096".
inline std::vector<pybind11::ssize_t> shape_of(const pybind11::array& a) { return {a.shape(), a.shape() + a.ndim()}; }
inline std::string shape_text(const pybind11::array& a) { return fmt::format("{}", fmt::join(shape_of(a), ", ")); }

/// `a` as the C-contiguous array of T it must already be - a large input is checked, never
/// copied silently: TypeError "<name>: must be a C-contiguous <dtype> array <what>, got dtype
/// ... (not contiguous); np.ascontiguousarray(<name>, np.<dtype>) makes one".
template <typename T>
pybind11::array_t<T, pybind11::array::c_style> exact_array(const pybind11::handle& value, const char* name, const char* what) {
  using exact = pybind11::array_t<T, pybind11::array::c_style>;
  if (!pybind11::isinstance<pybind11::array>(value)) {
    const auto want = std::string(pybind11::str(pybind11::dtype::of<T>()));
    throw pybind11::type_error(fmt::format("{}: must be a C-contiguous {} array {}, got {}; np.ascontiguousarray({}, np.{}) makes one", name, want,
                                           what, std::string(pybind11::str(value.get_type().attr("__name__"))), name, want));
  }
  const auto a = pybind11::reinterpret_borrow<pybind11::array>(value);
  if (!pybind11::isinstance<exact>(a) || !(a.flags() & pybind11::array::c_style)) {
    const auto want = std::string(pybind11::str(pybind11::dtype::of<T>()));
    throw pybind11::type_error(fmt::format("{}: must be a C-contiguous {} array {}, got dtype {} ({}); np.ascontiguousarray({}, np.{}) makes one",
                                           name, want, what, std::string(pybind11::str(a.dtype())),
                                           a.flags() & pybind11::array::c_style ? "contiguous" : "not contiguous", name, want));
  }
  return pybind11::reinterpret_borrow<exact>(a);
}

/// `value` as a Python int, if it is a whole number (an int or a NumPy integer; not a bool or a
/// float); TypeError naming it otherwise.
inline pybind11::object as_python_int(const pybind11::handle& value, const char* name) {
  if (PyBool_Check(value.ptr()) || !PyIndex_Check(value.ptr())) {
    throw pybind11::type_error(fmt::format("{}: must be a whole number, got {} ({})", name, std::string(pybind11::repr(value)),
                                           std::string(pybind11::str(value.get_type().attr("__name__")))));
  }
  return pybind11::reinterpret_steal<pybind11::object>(PyNumber_Index(value.ptr()));
}

/// An integer argument as Python gives it (an int or a NumPy integer; not a bool or a float), in
/// [min, max]: TypeError / ValueError naming it ("train = -1; must be >= 0"), not pybind11's
/// "incompatible function arguments", which names no argument.
inline long long whole_number(const pybind11::handle& value, const char* name, long long min,
                              long long max = std::numeric_limits<long long>::max()) {
  const auto big = as_python_int(value, name);
  int overflow = 0;
  const long long v = PyLong_AsLongLongAndOverflow(big.ptr(), &overflow);
  if (overflow != 0 || v < min || v > max) {
    const std::string range = max == std::numeric_limits<long long>::max() ? fmt::format("must be >= {}", min)
                                                                           : fmt::format("must be in [{}, {}]", min, max);
    throw pybind11::value_error(fmt::format("{} = {}; {}", name, std::string(pybind11::str(big)), range));
  }
  return v;
}

/// The same for an unsigned 64-bit argument (a seed: every value the CLI's --seed takes).
inline std::uint64_t unsigned_whole_number(const pybind11::handle& value, const char* name) {
  const auto big = as_python_int(value, name);
  const unsigned long long v = PyLong_AsUnsignedLongLong(big.ptr());
  if (PyErr_Occurred() != nullptr) {
    PyErr_Clear();
    throw pybind11::value_error(fmt::format("{} = {}; must be in [0, 2^64 - 1]", name, std::string(pybind11::str(big))));
  }
  return v;
}

/// A `threads` argument: in [1, 4 x the cores], as the CLI's --threads.
inline int thread_count(const pybind11::handle& value) {
  const long long cores = std::max(1u, std::thread::hardware_concurrency());
  return static_cast<int>(whole_number(value, "threads", 1, 4 * cores));
}

/// A NumPy array that owns `values` (moved into it, not copied), of the given shape: the arrays
/// the library returns in std::vectors reach Python without a copy.
template <typename T>
pybind11::array owning_array(std::vector<T>&& values, std::vector<pybind11::ssize_t> shape) {
  auto* held = new std::vector<T>(std::move(values));
  const pybind11::capsule free_when_done(held, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return pybind11::array_t<T>(shape, held->data(), free_when_done);
}

/// A dataset header as the dict csipos.Dataset.header gives and csipos.write_dataset takes.
pybind11::dict header_to_dict(const io::dataset_header& header);
/// The header a dict describes; ValueError naming the key ("header['aps'][0]: missing 'num_rx'").
io::dataset_header header_from_dict(const pybind11::dict& d);

/// A chunk's rows as the dict csipos.Dataset.read gives ({"csi": [per AP], "positions", and
/// "time_s" and "valid" where the header has them}); the chunk's buffers become the arrays.
pybind11::dict rows_to_dict(io::dataset_chunk&& chunk, const io::dataset_header& header);

/// The arrays of a rows dict, checked against the header's shapes (ValueError / TypeError
/// naming the key): complex64 CSI as given (never copied to convert), the rest converted.
struct row_arrays {
  std::vector<pybind11::array_t<cf32, pybind11::array::c_style>> csi;  // per AP [N, W, MR, MT]
  std::optional<f64_array> positions;                                  // [N, D]
  std::optional<f64_array> time_s;                                     // [N]
  std::vector<pybind11::array_t<std::uint8_t, pybind11::array::c_style | pybind11::array::forcecast>> valid;  // per AP [N]
  std::size_t n = 0;
};
/// Checks `rows` against `header` and sets its has_time / has_valid to what the rows hold.
row_arrays row_arrays_of(const pybind11::dict& rows, io::dataset_header& header, bool positions_required);
/// Rows [first, first + count) of `a` into `chunk` (reallocated to `count` rows when its shape
/// differs); with header.has_valid set and no valid flags in `a`, every row is heard (1). The
/// GIL may be released meanwhile.
void copy_rows(const row_arrays& a, const io::dataset_header& header, std::size_t first, std::size_t count, io::dataset_chunk& chunk);

/// csipos.Dataset, csipos.write_dataset: dataset files to and from arrays (io/dataset.h).
/// Raises ValueError unless p [k] is a probability map: every entry finite and >= 0, the sum 1
/// within 1e-3 (the rule a live report's maps obey). `where` is its index without the closing
/// bracket ("maps[3, 1"): the message names the map ("maps[3, 1]") or its cell ("maps[3, 1, 7]").
void check_probability_map(const float* p, std::size_t k, const std::string& where);

/// Raises ValueError unless every grid coordinate of points [K, D] is finite; `name` names them.
void check_finite_points(const double* points, std::size_t k, std::size_t d, const char* name);

void add_dataset(pybind11::module_& m);
/// csipos.features: CSI [N, W, MR, MT] complex64 -> features (features/extractor.h).
void add_features(pybind11::module_& m);
/// csipos.fuse: the paper's fusion rules on B' maps or moments per sample (fusion/fuse.h).
void add_fusion(pybind11::module_& m);
/// csipos.Grid, csipos.targets: the maps' grid and the training targets (grid/).
void add_grid(pybind11::module_& m);
/// csipos.errors, csipos.summary: the distance-error metrics (eval/metrics.h).
void add_metrics(pybind11::module_& m);
/// csipos.simulate: a simulated campaign as arrays or files (pipeline/campaign.h).
void add_simulate(pybind11::module_& m);
/// csipos.import_nexmon, import_intel5300, import_esp32: captures decoded into arrays (io/).
void add_capture(pybind11::module_& m);

}  // namespace csipos::python
