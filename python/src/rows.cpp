// SPDX-License-Identifier: MIT
// A dataset's header and rows as Python dicts of NumPy arrays, both ways (bindings.h): what
// csipos.Dataset reads, csipos.write_dataset writes, csipos.simulate returns and csipos.Model
// and csipos.Locator take. Compiled into both extension modules.
#include "bindings.h"
#include "csipos/core/error.h"
#include "csipos/io/dataset.h"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <set>
#include <type_traits>

namespace py = pybind11;

namespace csipos::python {

py::dict header_to_dict(const io::dataset_header& h) {
  py::list aps;
  for (const auto& ap : h.aps) {
    py::dict a;
    a["name"] = ap.name;
    a["num_rx"] = ap.num_rx;
    a["num_tx"] = ap.num_tx;
    if (ap.position_m) a["position_m"] = std::vector<double>(ap.position_m->begin(), ap.position_m->end());
    aps.append(a);
  }
  py::dict d;
  d["scenario"] = h.scenario;
  d["created_by"] = h.created_by;
  d["num_dims"] = h.num_dims;
  d["aps"] = aps;
  d["carrier_hz"] = h.numerology.carrier_hz;
  d["bandwidth_hz"] = h.numerology.bandwidth_hz;
  d["num_subcarriers"] = h.numerology.num_subcarriers;
  d["subcarrier_spacing_hz"] = h.numerology.subcarrier_spacing_hz;
  d["cp_length"] = h.numerology.cp_length;
  d["used"] = h.numerology.used_subcarriers;
  d["area_min_m"] = h.area_min_m;
  d["area_max_m"] = h.area_max_m;
  return d;
}

namespace {

// What an entry of type T must be, as errors say it.
template <typename T>
constexpr const char* expected_text() {
  if constexpr (std::is_same_v<T, int>) return "an integer";
  else if constexpr (std::is_same_v<T, double>) return "a number";
  else if constexpr (std::is_same_v<T, std::string>) return "a string";
  else if constexpr (std::is_same_v<T, std::vector<int>>) return "a list of integers";
  else if constexpr (std::is_same_v<T, std::vector<double>>) return "a list of numbers";
  else if constexpr (std::is_same_v<T, std::array<double, 3>>) return "3 numbers";
  else if constexpr (std::is_same_v<T, py::dict>) return "a dict";
  else return "a list";
}

// One entry of a dict as T; ValueError "header['aps'][0]['num_rx']: must be an integer, got str".
template <typename T>
T entry(const py::handle& value, const std::string& where) {
  try {
    return value.cast<T>();
  } catch (const py::cast_error&) {
    throw py::value_error(fmt::format("{}: must be {}, got {}", where, expected_text<T>(), std::string(py::str(py::type::of(value).attr("__name__")))));
  }
}

void reject_unknown_keys(const py::dict& d, const std::set<std::string>& known, const std::string& where) {
  for (const auto& [key, value] : d) {
    const auto name = std::string(py::str(key));
    if (!known.contains(name)) {
      throw py::value_error(fmt::format("{}: unknown key '{}' (known: {})", where, name, fmt::join(known, ", ")));
    }
  }
}

}  // namespace

io::dataset_header header_from_dict(const py::dict& d) {
  reject_unknown_keys(d,
                      {"scenario", "created_by", "num_dims", "aps", "carrier_hz", "bandwidth_hz", "num_subcarriers",
                       "subcarrier_spacing_hz", "cp_length", "used", "area_min_m", "area_max_m"},
                      "header");
  for (const char* key : {"aps", "bandwidth_hz"}) {
    if (!d.contains(key)) throw py::value_error(fmt::format("header: missing '{}'", key));
  }
  io::dataset_header h;
  const auto carrier_hz = d.contains("carrier_hz") ? entry<double>(d["carrier_hz"], "header['carrier_hz']") : h.numerology.carrier_hz;
  // What the dict leaves out is the numerology of its bandwidth (core/ofdm_numerology.h): HE's
  // when the spacing is HE's 78.125 kHz, else VHT's.
  const double bandwidth = entry<double>(d["bandwidth_hz"], "header['bandwidth_hz']");
  const bool he = d.contains("subcarrier_spacing_hz") &&
                  entry<double>(d["subcarrier_spacing_hz"], "header['subcarrier_spacing_hz']") < 312.5e3;
  h.numerology = numerology_at_spacing(bandwidth, he ? 78.125e3 : 312.5e3, carrier_hz);
  if (d.contains("num_subcarriers")) h.numerology.num_subcarriers = entry<int>(d["num_subcarriers"], "header['num_subcarriers']");
  if (d.contains("subcarrier_spacing_hz")) {
    h.numerology.subcarrier_spacing_hz = entry<double>(d["subcarrier_spacing_hz"], "header['subcarrier_spacing_hz']");
  }
  if (d.contains("cp_length")) h.numerology.cp_length = entry<int>(d["cp_length"], "header['cp_length']");
  if (d.contains("used")) h.numerology.used_subcarriers = entry<std::vector<int>>(d["used"], "header['used']");
  if (d.contains("num_dims")) h.num_dims = entry<int>(d["num_dims"], "header['num_dims']");
  if (d.contains("scenario")) h.scenario = entry<std::string>(d["scenario"], "header['scenario']");
  if (d.contains("created_by")) h.created_by = entry<std::string>(d["created_by"], "header['created_by']");
  if (d.contains("area_min_m")) h.area_min_m = entry<std::vector<double>>(d["area_min_m"], "header['area_min_m']");
  if (d.contains("area_max_m")) h.area_max_m = entry<std::vector<double>>(d["area_max_m"], "header['area_max_m']");
  const auto aps = entry<py::sequence>(d["aps"], "header['aps']");
  for (std::size_t b = 0; b < aps.size(); ++b) {
    const auto where = fmt::format("header['aps'][{}]", b);
    const auto a = entry<py::dict>(aps[b], where);
    reject_unknown_keys(a, {"name", "num_rx", "num_tx", "position_m"}, where);
    io::ap_info ap;
    for (const char* key : {"name", "num_rx", "num_tx"}) {
      if (!a.contains(key)) throw py::value_error(fmt::format("{}: missing '{}'", where, key));
    }
    ap.name = entry<std::string>(a["name"], where + "['name']");
    ap.num_rx = entry<int>(a["num_rx"], where + "['num_rx']");
    ap.num_tx = entry<int>(a["num_tx"], where + "['num_tx']");
    if (a.contains("position_m") && !a["position_m"].is_none()) ap.position_m = entry<std::array<double, 3>>(a["position_m"], where + "['position_m']");
    h.aps.push_back(std::move(ap));
  }
  return h;
}

// The rows of a chunk as arrays; its buffers become the arrays' memory (no copy).
py::dict rows_to_dict(io::dataset_chunk&& c, const io::dataset_header& h) {
  const auto n = static_cast<py::ssize_t>(c.num_samples);
  py::list csi, valid;
  for (std::size_t b = 0; b < h.aps.size(); ++b) {
    csi.append(owning_array(std::move(c.csi[b]), {n, h.numerology.num_subcarriers, h.aps[b].num_rx, h.aps[b].num_tx}));
    if (h.has_valid) valid.append(owning_array(std::move(c.valid[b]), {n}).attr("view")("bool"));
  }
  py::dict d;
  d["csi"] = csi;
  d["positions"] = owning_array(std::move(c.positions), {n, static_cast<py::ssize_t>(h.num_dims)});
  if (h.has_time) d["time_s"] = owning_array(std::move(c.time_s), {n});
  if (h.has_valid) d["valid"] = valid;
  return d;
}

row_arrays row_arrays_of(const py::dict& rows, io::dataset_header& h, bool positions_required) {
  reject_unknown_keys(rows, {"csi", "positions", "time_s", "valid"}, "rows");
  if (!rows.contains("csi")) throw py::value_error("rows: missing 'csi'");
  const auto csi = entry<py::sequence>(rows["csi"], "rows['csi']");
  if (csi.size() != h.aps.size()) {
    throw py::value_error(fmt::format("rows['csi']: one array per AP: the header has {} APs, the rows {}", h.aps.size(), csi.size()));
  }
  row_arrays a;
  for (std::size_t b = 0; b < h.aps.size(); ++b) {
    const auto name = fmt::format("rows['csi'][{}]", b);
    a.csi.push_back(exact_array<cf32>(csi[b], name.c_str(), "[N, W, MR, MT]"));
    if (b == 0) a.n = a.csi[0].ndim() == 4 ? static_cast<std::size_t>(a.csi[0].shape(0)) : 0;
    const std::vector<py::ssize_t> want{static_cast<py::ssize_t>(a.n), h.numerology.num_subcarriers, h.aps[b].num_rx, h.aps[b].num_tx};
    if (shape_of(a.csi.back()) != want) {
      throw py::value_error(fmt::format("{}: must have shape ({}) (N, W, MR, MT of AP '{}'), got ({})", name, fmt::join(want, ", "), h.aps[b].name,
                                        shape_text(a.csi.back())));
    }
  }
  const auto n = static_cast<py::ssize_t>(a.n);
  if (rows.contains("positions") && !rows["positions"].is_none()) {
    a.positions = f64_array::ensure(rows["positions"]);
    if (!*a.positions || shape_of(*a.positions) != std::vector<py::ssize_t>{n, h.num_dims}) {
      throw py::value_error(fmt::format("rows['positions']: must have shape ({}, {}), metres", n, h.num_dims));
    }
  } else if (positions_required) {
    throw py::value_error("rows: missing 'positions'");
  }
  if (rows.contains("time_s") && !rows["time_s"].is_none()) {
    a.time_s = f64_array::ensure(rows["time_s"]);
    if (!*a.time_s || shape_of(*a.time_s) != std::vector<py::ssize_t>{n}) throw py::value_error(fmt::format("rows['time_s']: must have shape ({}), seconds", n));
  }
  h.has_time = a.time_s.has_value();
  if (rows.contains("valid") && !rows["valid"].is_none()) {
    const auto valid = entry<py::sequence>(rows["valid"], "rows['valid']");
    if (valid.size() != h.aps.size()) throw py::value_error(fmt::format("rows['valid']: one [N] array per AP ({}), got {}", h.aps.size(), valid.size()));
    for (std::size_t b = 0; b < valid.size(); ++b) {
      // Flags, not numbers: a float (0.5) or -1 would be cast to a flag silently.
      const auto given = py::array::ensure(valid[b]);
      if (given && given.dtype().kind() != 'b' && given.dtype().kind() != 'i' && given.dtype().kind() != 'u') {
        throw py::value_error(fmt::format("rows['valid'][{}]: must be bool (or 0/1 integers), got dtype {}", b, py::str(given.dtype()).cast<std::string>()));
      }
      a.valid.push_back(decltype(a.valid)::value_type::ensure(valid[b]));
      if (!a.valid.back() || shape_of(a.valid.back()) != std::vector<py::ssize_t>{n}) {
        throw py::value_error(fmt::format("rows['valid'][{}]: must have shape ({}), 1 where the AP heard the packet", b, n));
      }
      if (given.dtype().kind() != 'b') {
        const auto as_i64 = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(valid[b]);
        for (py::ssize_t i = 0; i < n; ++i) {
          if (as_i64.data()[i] != 0 && as_i64.data()[i] != 1) {
            throw py::value_error(fmt::format("rows['valid'][{}][{}] = {}; must be 0 or 1", b, i, as_i64.data()[i]));
          }
        }
      }
    }
  }
  h.has_valid = !a.valid.empty();
  return a;
}

void copy_rows(const row_arrays& a, const io::dataset_header& h, std::size_t first, std::size_t count, io::dataset_chunk& chunk) {
  if (chunk.num_samples != count || chunk.csi.size() != h.aps.size() || chunk.valid.size() != (h.has_valid ? h.aps.size() : 0)) {
    chunk = io::make_chunk(h, count);
  }
  const auto d = static_cast<std::size_t>(h.num_dims);
  if (a.positions) std::copy_n(a.positions->data() + first * d, count * d, chunk.positions.begin());
  if (a.time_s) std::copy_n(a.time_s->data() + first, count, chunk.time_s.begin());
  for (std::size_t b = 0; b < h.aps.size(); ++b) {
    const std::size_t row = static_cast<std::size_t>(h.numerology.num_subcarriers) * static_cast<std::size_t>(h.aps[b].num_rx) *
                            static_cast<std::size_t>(h.aps[b].num_tx);
    std::copy_n(a.csi[b].data() + first * row, count * row, chunk.csi[b].begin());
    if (h.has_valid && !a.valid.empty()) std::copy_n(a.valid[b].data() + first, count, chunk.valid[b].begin());
  }
}

}  // namespace csipos::python
