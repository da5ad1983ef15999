// SPDX-License-Identifier: MIT
// csipos.Dataset and csipos.write_dataset: the csipos dataset file (io/dataset.h,
// docs/dataset-format.md) read into and written from NumPy arrays. A read lands in the buffers
// that become the arrays: HDF5 writes each row once, and nothing copies it afterwards.
#include "bindings.h"
#include "csipos/core/error.h"
#include "csipos/io/dataset.h"
#include "csipos/io/output_path.h"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <algorithm>
#include <memory>
#include <optional>

namespace py = pybind11;

namespace csipos::python {

namespace {

class dataset {
 public:
  explicit dataset(const std::filesystem::path& path) : reader_(std::make_shared<io::dataset_reader>(path)) {}

  const io::dataset_reader& reader() const { return *held(); }
  // The reader, shared with the caller: a read that releases the GIL keeps it alive even if
  // another thread closes the dataset meanwhile.
  std::shared_ptr<const io::dataset_reader> held() const {
    if (!reader_) throw py::value_error("the dataset is closed");
    return reader_;
  }
  void close() { reader_.reset(); }

  py::dict read(std::int64_t first_row, std::optional<std::int64_t> count) const {
    const auto keep = held();
    const auto& r = *keep;
    if (first_row < 0 || static_cast<std::uint64_t>(first_row) > r.num_samples()) {
      throw py::index_error(fmt::format("first = {}: the dataset has {} rows{}", first_row, r.num_samples(),
                                        first_row < 0 ? " (counted from 0; no negative index)" : ""));
    }
    if (count && *count < 0) throw py::value_error(fmt::format("count = {}; must be >= 0", *count));
    const auto first = static_cast<std::size_t>(first_row);
    io::dataset_chunk c;
    {
      const py::gil_scoped_release unlocked;
      c = r.read(first, count ? static_cast<std::size_t>(*count) : r.num_samples() - first);
    }
    return rows_to_dict(std::move(c), r.header());
  }

 private:
  std::shared_ptr<const io::dataset_reader> reader_;
};

// for first, rows in ds.chunks(4096): ... - the rows in order, one read per chunk.
struct chunk_iterator {
  const dataset* ds;
  py::object keep_alive;
  std::size_t next = 0, rows = 0;
};

std::size_t write_dataset(const std::filesystem::path& path, const py::dict& header_dict, const py::dict& rows, std::size_t chunk_rows,
                          const std::optional<std::string>& created_by) {
  auto h = header_from_dict(header_dict);
  // A header read from another file names the tool that wrote that one: this file is written here.
  h.created_by = created_by.value_or("csipos (Python) write_dataset");
  if (chunk_rows == 0) throw py::value_error("chunk_rows = 0; must be >= 1");
  if (!header_dict.contains("num_dims") && rows.contains("positions")) {  // D from the positions, then
    const auto positions = f64_array::ensure(rows["positions"]);
    if (positions && positions.ndim() == 2) h.num_dims = static_cast<int>(positions.shape(1));
  }
  const auto a = row_arrays_of(rows, h, true);
  const py::gil_scoped_release unlocked;
  io::check_output_path(path, {}, io::output_kind::dataset);  // as the CLI: no directory, link, device or unwritable place
  io::dataset_writer writer(path, h);
  io::dataset_chunk chunk;
  for (std::size_t first = 0; first < a.n; first += chunk_rows) {
    copy_rows(a, h, first, std::min(chunk_rows, a.n - first), chunk);
    writer.append(chunk);
  }
  writer.commit();
  return a.n;
}

}  // namespace

void add_dataset(py::module_& m) {
  py::class_<chunk_iterator>(m, "DatasetChunks", "An iterator over a dataset's rows, chunk by chunk: (first row, rows) pairs.")
      .def("__iter__", [](chunk_iterator& it) -> chunk_iterator& { return it; })
      .def("__next__", [](chunk_iterator& it) {
        if (it.next >= it.ds->reader().num_samples()) throw py::stop_iteration();
        const auto first = it.next;
        it.next += it.rows;
        return py::make_tuple(first, it.ds->read(first, it.rows));
      });

  py::class_<dataset>(m, "Dataset", R"(A csipos dataset file (docs/dataset-format.md), opened and checked.

Dataset(path) reads the header and checks every attribute and shape; reads check the values.
ds.header: the dict csipos.write_dataset takes (aps with name, num_rx, num_tx, position_m [m];
carrier_hz, bandwidth_hz, num_subcarriers, subcarrier_spacing_hz, cp_length, used: the trained
tones as array indices; num_dims; scenario; area_min_m / area_max_m; created_by).
len(ds): rows N. Usable as a context manager (closed on exit).)")
      .def(py::init<const std::filesystem::path&>(), py::arg("path"))
      .def_property_readonly("path", [](const dataset& d) { return d.reader().path().string(); })
      .def_property_readonly("header", [](const dataset& d) { return header_to_dict(d.reader().header()); })
      .def("__len__", [](const dataset& d) { return d.reader().num_samples(); })
      .def("read", &dataset::read, py::arg("first") = 0, py::arg("count") = py::none(),
           R"(Rows [first, first + count) (count: to the end; clipped to the end) as
{"csi": one complex64 [n, W, MR, MT] array per AP (untrained tones 0), "positions": [n, D] [m],
"time_s": [n] [s] (when the file has it), "valid": one bool [n] array per AP (when the file has
it)}. The arrays own the buffers HDF5 read into: no copy. The GIL is released while reading.)")
      .def(
          "chunks",
          [](py::object self, std::size_t rows) {
            if (rows == 0) throw py::value_error("rows = 0; must be >= 1");
            return chunk_iterator{&self.cast<const dataset&>(), self, 0, rows};
          },
          py::arg("rows") = 4096, "Iterates over the rows in order, `rows` at a time: (first row, the dict read() returns) pairs.")
      .def("positions", [](const dataset& d) { return owning_array(d.reader().read_positions(), {static_cast<py::ssize_t>(d.reader().num_samples()), d.reader().header().num_dims}); },
           "All positions [N, D] [m].")
      .def("close", &dataset::close, "Closes the file; later reads raise ValueError.")
      .def("__enter__", [](py::object self) { return self; })
      .def("__exit__", [](dataset& d, const py::args&) { d.close(); })
      .def("__repr__", [](const dataset& d) {
        const auto& h = d.reader().header();
        return fmt::format("csipos.Dataset('{}': {} rows, {} AP{}, W = {})", d.reader().path().string(), d.reader().num_samples(), h.aps.size(),
                           h.aps.size() == 1 ? "" : "s", h.numerology.num_subcarriers);
      });

  m.def("write_dataset", &write_dataset, py::arg("path"), py::arg("header"), py::arg("rows"), py::kw_only(), py::arg("chunk_rows") = 4096,
        py::arg("created_by") = py::none(),
        R"(Writes a csipos dataset file from arrays, as csipos simulate and csipos import do.

header: the dict Dataset.header gives (required: aps, each with name, num_rx, num_tx, and
bandwidth_hz; what else it leaves out is the VHT numerology of that bandwidth); rows: the dict
Dataset.read gives - "csi": one complex64 [N, W, MR, MT] array per AP, C-contiguous; "positions"
[N, D] [m]; optional "time_s" [N] [s] and "valid" (one [N] array per AP). The file appears only
once complete (written to <path>.partial, then renamed); untrained tones are stored as 0, as the
format requires. The file's created_by is `created_by` (default "csipos (Python) write_dataset"),
not the header's: that names the tool that wrote the file the header came from. An existing file
at path is replaced only if it is a csipos dataset (ValueError otherwise: someone's other data).
Returns the rows written. The GIL is released while writing.)");
}

}  // namespace csipos::python
