// SPDX-License-Identifier: MIT
// csipos.simulate: a simulated measurement campaign (pipeline/campaign.h) as NumPy arrays - the
// rows `csipos simulate` writes to train.h5 and test.h5, bit for bit.
#include "bindings.h"
#include "csipos/core/error.h"
#include "csipos/io/dataset.h"
#include "csipos/pipeline/campaign.h"
#include "csipos/sim/scenario.h"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <unistd.h>

#include <complex>
#include <memory>
#include <optional>

namespace py = pybind11;

namespace csipos::python {
namespace {

py::dict simulate(std::optional<std::string> scenario, std::optional<std::string> config_json, const py::object& train_rows,
                  const py::object& test_rows, const py::object& seed_value, const py::object& threads_value,
                  std::optional<std::filesystem::path> out_dir) {
  const auto train = static_cast<std::size_t>(whole_number(train_rows, "train", 1));
  const auto test = static_cast<std::size_t>(whole_number(test_rows, "test", 1));
  const auto seed = unsigned_whole_number(seed_value, "seed");
  const int threads = thread_count(threads_value);
  // One room: a preset or a JSON scenario (which names its own preset), never both.
  if (scenario && config_json) throw py::value_error(fmt::format("give scenario ('{}') or config, not both (a config names its preset)", *scenario));
  pipeline::campaign_request request;
  request.scenario = config_json ? sim::scenario_from_json(*config_json, "config") : sim::preset(scenario.value_or("lab-los"));
  request.seed = seed;
  request.num_train = train;
  request.num_test = test;
  request.num_threads = threads;
  request.created_by = "csipos (Python) simulate";
  const auto header = pipeline::campaign_header(request.scenario);
  py::dict out;
  out["header"] = header_to_dict(header);
  if (out_dir) {
    request.out_dir = *out_dir;
    pipeline::campaign_summary written;
    {
      const py::gil_scoped_release unlocked;
      written = pipeline::simulate_campaign(request);
    }
    out["train"] = written.train_path.string();
    out["test"] = written.test_path.string();
    return out;
  }
  pipeline::validate(request);
  io::validate(header);  // as the files' writer checks it (two APs of one name, ...)
  // In memory, the rows must fit it (the command line checks the disk the same way).
  std::size_t row_bytes = static_cast<std::size_t>(header.num_dims) * sizeof(double) + sizeof(double);
  for (const auto& ap : header.aps) {
    row_bytes += static_cast<std::size_t>(header.numerology.num_subcarriers * ap.num_rx * ap.num_tx) * sizeof(std::complex<float>);
  }
  const double need = static_cast<double>(row_bytes) * (static_cast<double>(train) + static_cast<double>(test));
  const double memory = static_cast<double>(::sysconf(_SC_PHYS_PAGES)) * static_cast<double>(::sysconf(_SC_PAGESIZE));
  if (memory > 0 && need > memory) {
    throw py::value_error(fmt::format("simulate: {} + {} rows need {:.3g} GB in memory, and this machine has {:.3g} GB: fewer rows, or out= "
                                      "to write them to files", train, test, need / 1e9, memory / 1e9));
  }
  // Each split's rows as they come, chunk after chunk, gathered into one chunk of all of them.
  std::array<io::dataset_chunk, 2> rows;
  for (std::size_t s = 0; s < 2; ++s) {
    const std::size_t n = s == 0 ? train : test;
    rows[s].positions.reserve(n * static_cast<std::size_t>(header.num_dims));
    rows[s].time_s.reserve(n);
    rows[s].csi.resize(header.aps.size());
  }
  {
    const py::gil_scoped_release unlocked;
    pipeline::simulate_campaign_rows(request, [&](pipeline::campaign_split split, std::size_t, const io::dataset_chunk& chunk) {
      auto& r = rows[split == pipeline::campaign_split::train ? 0 : 1];
      r.num_samples += chunk.num_samples;
      r.positions.insert(r.positions.end(), chunk.positions.begin(), chunk.positions.end());
      r.time_s.insert(r.time_s.end(), chunk.time_s.begin(), chunk.time_s.end());
      for (std::size_t b = 0; b < chunk.csi.size(); ++b) r.csi[b].insert(r.csi[b].end(), chunk.csi[b].begin(), chunk.csi[b].end());
    });
  }
  out["train"] = rows_to_dict(std::move(rows[0]), header);
  out["test"] = rows_to_dict(std::move(rows[1]), header);
  return out;
}

}  // namespace

void add_simulate(py::module_& m) {
  m.def("simulate", &simulate, py::arg("scenario") = py::none(), py::kw_only(), py::arg("config") = py::none(), py::arg("train") = 1000,
        py::arg("test") = 200, py::arg("seed") = 1, py::arg("threads") = 2, py::arg("out") = py::none(),
        R"(A simulated measurement campaign, as `csipos simulate` makes it (docs/simulator.md).

scenario: a preset (lab-los, the default; livingroom-nlos, kitchen-nlos, livingroom-multipoint); config: a
scenario as JSON text instead, not with scenario (`csipos simulate --dump-config` prints one); train, test: rows;
seed; threads (the GIL is released meanwhile).

Returns {"header": the room (aps with names and positions [m], carrier_hz, num_subcarriers,
used: the trained tones, area_min_m / area_max_m), "train": rows, "test": rows}, rows being
{"csi": one complex64 [N, W, MR, MT] array per AP, "positions": [N, 2] [m], "time_s": [N]} -
the rows of train.h5 and test.h5 bit for bit (untrained tones 0).

out: a directory instead - train.h5 and test.h5 are written there (created if missing), as
`csipos simulate --out` writes them, and "train" and "test" are their paths.)");
}

}  // namespace csipos::python
