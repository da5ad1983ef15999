// SPDX-License-Identifier: MIT
// csipos._core, the Torch-free part of the Python package `csipos` (docs/python.md):
// python/csipos/__init__.py brings its names into `csipos` and loads csipos._model (LibTorch)
// only when Model or Locator is first used. Errors from the library reach Python as ValueError
// with the library's one-line message.
#include "bindings.h"
#include "csipos/core/error.h"

namespace py = pybind11;

PYBIND11_MODULE(_core, m) {
  m.doc() = "csipos: CSI-based indoor positioning with probability fusion - the C++ kernels on NumPy arrays";
  m.attr("__version__") = "0.1.0";
  csipos::python::register_error_translator();
  csipos::python::add_features(m);
  csipos::python::add_grid(m);  // before fuse, whose docstrings name it
  csipos::python::add_fusion(m);
  csipos::python::add_metrics(m);
  csipos::python::add_simulate(m);
  csipos::python::add_capture(m);
  csipos::python::add_dataset(m);
}
