// SPDX-License-Identifier: MIT
// The pieces of the `csipos` Python module, one concept per file (python/src/*.cpp), each
// adding its functions to the module.
#pragma once

#include <pybind11/pybind11.h>

namespace csipos::python {

/// csipos.features: CSI [N, W, MR, MT] complex64 -> features (features/extractor.h).
void add_features(pybind11::module_& m);
/// csipos.fuse: the paper's fusion rules on B' maps or moments per sample (fusion/fuse_sample.h).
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
