// SPDX-License-Identifier: MIT
// csipos.import_nexmon, import_intel5300, import_esp32: a capture decoded into NumPy arrays (the
// importers of io/, as `csipos import` runs them), with the account of what was dropped.
#include "bindings.h"
#include "csipos/core/error.h"
#include "csipos/capture/esp32.h"
#include "csipos/capture/format_guess.h"
#include "csipos/capture/feitcsi.h"
#include "csipos/capture/picoscenes.h"
#include "csipos/capture/intel5300.h"
#include "csipos/capture/nexmon.h"
#include "csipos/capture/nexmon_import.h"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <cmath>
#include <optional>

namespace py = pybind11;

namespace csipos::python {
namespace {

py::dict capture_dict(capture::csi_capture&& c) {
  const auto n = static_cast<py::ssize_t>(c.num_rows());
  py::dict report;
  report["packets_read"] = c.report.packets_read;
  report["rows_kept"] = c.report.rows_kept;
  py::dict dropped;
  for (const auto& [why, count] : c.report.dropped) dropped[py::str(why)] = count;
  report["dropped"] = dropped;
  report["summary"] = c.report.summary();
  py::dict d;
  d["csi"] = owning_array(std::move(c.csi), {n, c.numerology.num_subcarriers, c.num_rx, c.num_tx});
  d["time_s"] = owning_array(std::move(c.time_s), {n});
  d["used"] = c.numerology.used_subcarriers;
  d["carrier_hz"] = c.numerology.carrier_hz;
  d["bandwidth_hz"] = c.numerology.bandwidth_hz;
  d["num_subcarriers"] = c.numerology.num_subcarriers;
  d["subcarrier_spacing_hz"] = c.numerology.subcarrier_spacing_hz;
  d["cp_length"] = c.numerology.cp_length;
  d["report"] = report;
  return d;
}

// An import that keeps no row is an error, as `csipos import`'s: an empty result would be read
// as an empty capture, and a file of another format as damaged records of this one.
template <typename Import>
py::dict imported(capture::capture_format format, const std::filesystem::path& path, Import&& run) {
  capture::csi_capture c;
  {
    const py::gil_scoped_release unlocked;
    try {
      c = run();
    } catch (const error& e) {  // libpcap's "unknown file format": say what the file is
      if (const auto hint = capture::other_format_hint(format, path); !hint.empty()) raise("{}{}", e.what(), hint);
      throw;
    }
    if (c.num_rows() == 0) {
      raise("'{}': no rows kept ({}){}", path.string(), c.report.summary(), capture::other_format_hint(format, path));
    }
  }
  return capture_dict(std::move(c));
}

}  // namespace

void add_capture(py::module_& m) {
  // (pybind11 copies docstrings: the temporaries below may go.)
  const std::string returns = R"(

Returns {"csi": complex64 [N, W, MR, MT] (untrained tones 0), "time_s": [N] capture times [s],
"used": the trained tones (array indices), "carrier_hz", "bandwidth_hz", "num_subcarriers",
"subcarrier_spacing_hz" (312.5 kHz; HE: 78.125 kHz), "cp_length" (the delay taps csipos uses),
"report": {"packets_read", "rows_kept", "dropped": {reason: count}, "summary"}}. A file of which no
row is kept raises ValueError with that account (and the format the file is, when it is another's).)";
  m.def("import_nexmon", [](const std::filesystem::path& path, const std::string& chip, bool q_before_i, int udp_port, std::optional<std::string> source_mac,
                            std::optional<int> channel, std::optional<double> bandwidth_hz, int num_rx, int num_tx, bool phy_status_words) {
    capture::nexmon_import_options o;
    o.decode.chip = capture::nexmon_chip_from_string(chip);
    o.decode.q_before_i = q_before_i;
    if (udp_port < 1 || udp_port > 65535) raise("udp_port = {}; must be in [1, 65535]", udp_port);
    o.udp_port = static_cast<std::uint16_t>(udp_port);
    if (source_mac) o.source_mac = capture::mac_from_string(*source_mac);
    o.channel = channel;
    o.bandwidth_hz = bandwidth_hz;
    o.num_rx = num_rx;
    o.num_tx = num_tx;
    o.phy_status_words = phy_status_words;
    return imported(capture::capture_format::nexmon, path, [&] { return capture::import_nexmon(path, o); });
  }, py::arg("path"), py::kw_only(), py::arg("chip") = "4366c0", py::arg("q_before_i") = false, py::arg("udp_port") = 5500,
     py::arg("source_mac") = py::none(), py::arg("channel") = py::none(), py::arg("bandwidth_hz") = py::none(), py::arg("num_rx") = 0,
     py::arg("num_tx") = 0, py::arg("phy_status_words") = true,
     (std::string("A Nexmon CSI pcap (nexmon_csi's UDP frames), as `csipos import nexmon` decodes it (docs/capture.md).\n\n"
                  "chip: 4339, 43455c0, 4358 or 4366c0; q_before_i: 43455c0 firmware before mid-2020; source_mac, channel, "
                  "bandwidth_hz: keep only those frames; num_rx, num_tx: a complete packet's RX cores and streams (0: the "
                  "largest seen + 1); phy_status_words: the PHY-status words of post-2020 firmware marked untrained.") + returns).c_str());
  m.def("import_intel5300", [](const std::filesystem::path& path, int channel, bool raw) {
    capture::intel5300_import_options o{.channel = channel, .raw = raw, .shape = {}};
    return imported(capture::capture_format::intel5300, path, [&] { return capture::import_intel5300(path, o); });
  }, py::arg("path"), py::kw_only(), py::arg("channel") = 36, py::arg("raw") = false,
     (std::string("An Intel 5300 CSI Tool log, as `csipos import intel5300` decodes it (docs/capture.md).\n\n"
                  "channel: the Wi-Fi channel (the log does not record it); raw: the int8 CSI instead of get_scaled_csi's.") + returns).c_str());
  // The shape kept of frames of several (csi_capture.h): RX, TX, trained tones; None = any.
  const auto shape_of_args = [](std::optional<int> num_rx, std::optional<int> num_tx, std::optional<int> num_tones) {
    capture::shape_selection s{.num_rx = num_rx, .num_tx = num_tx, .num_tones = num_tones};
    for (const auto& [name, v] : {std::pair{"num_rx", num_rx}, {"num_tx", num_tx}, {"num_tones", num_tones}}) {
      if (v && *v < 1) raise("{} = {}; must be at least 1 (or None: any)", name, *v);
    }
    return s;
  };
  m.def("import_feitcsi", [shape_of_args](const std::filesystem::path& path, std::optional<double> carrier_given, std::optional<std::string> source_mac,
                                          std::optional<int> num_rx, std::optional<int> num_tx, std::optional<int> num_tones) {
    // The file does not record the carrier: assumed, it is said, as the CLI's note says it.
    if (!carrier_given && PyErr_WarnEx(PyExc_UserWarning, "FeitCSI files do not record the carrier; 5180 MHz assumed (give carrier_hz, the "
                                                          "--frequency the capture was made at)", 1) != 0) {
      throw py::error_already_set();
    }
    const double carrier_hz = carrier_given.value_or(5.18e9);
    if (!(carrier_hz > 0) || !std::isfinite(carrier_hz)) raise("carrier_hz = {}; must be finite and positive", carrier_hz);
    capture::feitcsi_import_options o{.carrier_hz = carrier_hz, .source_mac = std::nullopt, .shape = shape_of_args(num_rx, num_tx, num_tones)};
    if (source_mac) o.source_mac = capture::mac_from_string(*source_mac);
    return imported(capture::capture_format::feitcsi, path, [&] { return capture::import_feitcsi(path, o); });
  }, py::arg("path"), py::kw_only(), py::arg("carrier_hz") = py::none(), py::arg("source_mac") = py::none(), py::arg("num_rx") = py::none(),
     py::arg("num_tx") = py::none(), py::arg("num_tones") = py::none(),
     (std::string("A FeitCSI capture (Intel AX200/AX210), as `csipos import feitcsi` decodes it (docs/capture.md).\n\n"
                  "carrier_hz: the capture's centre frequency (the file does not record it: without it 5.18 GHz, with a UserWarning); source_mac: keep only this "
                  "transmitter; num_rx, num_tx, num_tones: of frames of several shapes, keep this one (None: the most frequent).") + returns).c_str());
  m.def("import_picoscenes", [shape_of_args](const std::filesystem::path& path, std::optional<std::string> source_mac, std::optional<int> num_rx,
                                             std::optional<int> num_tx, std::optional<int> num_tones) {
    capture::picoscenes_import_options o{.source_mac = std::nullopt, .shape = shape_of_args(num_rx, num_tx, num_tones)};
    if (source_mac) o.source_mac = capture::mac_from_string(*source_mac);
    return imported(capture::capture_format::picoscenes, path, [&] { return capture::import_picoscenes(path, o); });
  }, py::arg("path"), py::kw_only(), py::arg("source_mac") = py::none(), py::arg("num_rx") = py::none(), py::arg("num_tx") = py::none(),
     py::arg("num_tones") = py::none(),
     (std::string("A PicoScenes capture (Intel AX200/AX210, Intel 5300), as `csipos import picoscenes` decodes it (docs/capture.md).\n\n"
                  "source_mac: keep only this transmitter; num_rx, num_tx, num_tones: of frames of several shapes, keep this one "
                  "(None: the most frequent).") + returns).c_str());
  m.def("import_esp32", [](const std::filesystem::path& path, const std::string& ltf, const std::string& source_mac) {
    capture::esp32_import_options o{.ltf = capture::esp32_ltf_from_string(ltf), .source_mac = source_mac};
    return imported(capture::capture_format::esp32, path, [&] { return capture::import_esp32(path, o); });
  }, py::arg("path"), py::kw_only(), py::arg("ltf") = "lltf", py::arg("source_mac") = "",
     (std::string("An ESP32-CSI-Tool CSV log, as `csipos import esp32` decodes it (docs/capture.md).\n\n"
                  "ltf: which training field's CSI; source_mac: keep only this transmitter (empty: all).") + returns).c_str());
}

}  // namespace csipos::python
