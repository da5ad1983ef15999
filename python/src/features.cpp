// SPDX-License-Identifier: MIT
// csipos.features: the paper's CSI features (Eq. CSIfeatures) of one AP's CSI, as `csipos
// features` computes them, on a NumPy array - read in place, written in place, the GIL released
// while the kernel runs.
#include "bindings.h"
#include "csipos/core/error.h"
#include "csipos/core/fields.h"
#include "csipos/core/ofdm_numerology.h"
#include "csipos/features/extractor.h"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <fmt/ranges.h>

#include <algorithm>
#include <complex>
#include <memory>
#include <optional>
#include <string_view>
#include <vector>

namespace py = pybind11;

namespace csipos::python {
namespace {

// The extractors of the last few configurations: building one (the LS operator, FFT plans) costs
// milliseconds, a notebook's loop calls features() on batch after batch with the same options.
// The cache is used with the GIL held, so the GIL guards it; a call holds its extractor by a
// shared_ptr while the GIL is released, so another thread's call that evicts it cannot free it.
struct extractor_key {
  features::feature_config config;
  std::vector<int> used;
  double carrier_hz, spacing_hz;
  int w, mr, mt, threads;
  bool operator==(const extractor_key&) const = default;
};

std::shared_ptr<const features::feature_extractor> cached_extractor(const extractor_key& key, const ofdm_numerology& numerology) {
  static std::vector<std::pair<extractor_key, std::shared_ptr<const features::feature_extractor>>> cache;
  for (auto it = cache.begin(); it != cache.end(); ++it) {
    if (it->first == key) {
      std::rotate(cache.begin(), it, it + 1);  // most recent first
      return cache.front().second;
    }
  }
  auto made = std::make_shared<const features::feature_extractor>(key.config, numerology, key.mr, key.mt, key.threads);
  if (cache.size() == 4) cache.pop_back();
  cache.insert(cache.begin(), {key, made});
  return made;
}

// Each feature_config field's name in errors ("feature_config::num_taps") and the argument of
// csipos.features that sets it, from the field list: the option's last spelling that is not a
// negation, without its dashes ("--compact,!--full-features" -> compact, "--taps" -> taps).
struct argument_name_collector {
  std::vector<std::pair<std::string, std::string>> names;
  template <typename T>
  void field(const char* key, const T&, const field_info& info) {
    std::string argument = key;
    for (std::string_view rest = info.flag ? info.flag : ""; !rest.empty();) {
      const auto comma = rest.find(',');
      const auto alias = rest.substr(0, comma);
      if (!alias.starts_with('!')) argument = std::string(alias.substr(alias.find_first_not_of('-')));
      rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 1);
    }
    std::replace(argument.begin(), argument.end(), '-', '_');
    names.emplace_back(std::string("feature_config::") + key, argument);
  }
};

const std::vector<std::pair<std::string, std::string>>& argument_names() {
  static const auto names = [] {
    argument_name_collector c;
    const features::feature_config config;
    visit_fields(c, config);
    return c.names;
  }();
  return names;
}

py::tuple features(const py::array& csi_in, const std::string& type, const std::string& delay, int taps, int first_tap,
                   bool per_tx, bool compact, std::optional<std::vector<int>> used, double carrier_hz, double spacing_hz,
                   const py::object& threads_value, std::optional<py::array> out_in) {
  // The shape first: a 3-D slice is the wrong shape before it is the wrong layout.
  if (py::isinstance<py::array>(csi_in) && py::reinterpret_borrow<py::array>(csi_in).ndim() != 4) {
    throw py::value_error(fmt::format("csi: must be [N, W, MR, MT], got {} dimensions", py::reinterpret_borrow<py::array>(csi_in).ndim()));
  }
  const int threads = thread_count(threads_value);
  const auto csi = exact_array<std::complex<float>>(csi_in, "csi", "[N, W, MR, MT]");
  if (csi.ndim() != 4) throw py::value_error(fmt::format("csi: must be [N, W, MR, MT], got {} dimensions", csi.ndim()));
  const auto n = static_cast<std::size_t>(csi.shape(0));
  const auto w = static_cast<int>(csi.shape(1)), mr = static_cast<int>(csi.shape(2)), mt = static_cast<int>(csi.shape(3));
  features::feature_config config;
  config.type = features::feature_type_from_string(type);
  config.delay = features::delay_method_from_string(delay);
  config.num_taps = taps;
  config.first_tap = first_tap;
  config.per_tx = per_tx;
  config.compact = compact;
  // The numerology of W at the spacing (VHT's 312.5 kHz or HE's 78.125 kHz); `used` overrides its
  // trained tones, as a dataset's /subcarriers_used does, and bounds the cyclic prefix as the
  // importers do (C <= the trained tones).
  if (spacing_hz != 312.5e3 && spacing_hz != 78.125e3) {
    throw py::value_error(fmt::format("subcarrier_spacing_hz = {}; must be 312500 (VHT) or 78125 (HE)", spacing_hz));
  }
  const double bandwidth = w * spacing_hz;
  if (bandwidth != 20e6 && bandwidth != 40e6 && bandwidth != 80e6 && bandwidth != 160e6) {
    throw py::value_error(fmt::format("csi: W = {} tones {:g} kHz apart span {:g} MHz; W must be {} (subcarrier_spacing_hz = {:g})", w,
                                      spacing_hz / 1e3, bandwidth / 1e6, spacing_hz == 312.5e3 ? "64, 128, 256 or 512" : "256, 512, 1024 or 2048",
                                      spacing_hz));
  }
  auto numerology = numerology_at_spacing(bandwidth, spacing_hz, carrier_hz);
  if (used) {
    // A bool mask arrives as 0s and 1s: no index list repeats a tone, so say what it is.
    if (used->size() > 2 && std::all_of(used->begin(), used->end(), [](int i) { return i == 0 || i == 1; })) {
      throw py::value_error(fmt::format("used: {} values of 0 and 1 look like a mask of the tones; give their indices (numpy.flatnonzero(mask))",
                                        used->size()));
    }
    for (const int i : *used) {
      if (i < 0 || i >= w) raise("used: subcarrier index {} is outside the W = {} array indices", i, w);
    }
    numerology.used_subcarriers = *used;
    numerology.cp_length = std::min(numerology.cp_length, static_cast<int>(used->size()));
  }
  try {
    validate(numerology);
  } catch (const error& e) {  // the tones checked are the argument `used`, not a library field
    std::string text = e.what();
    const std::string field = "ofdm_numerology::used_subcarriers";
    if (const auto at = text.find(field); at != std::string::npos) text.replace(at, field.size(), "used");
    throw py::value_error(text);
  }
  std::shared_ptr<const features::feature_extractor> held;
  try {
    held = cached_extractor({config, numerology.used_subcarriers, carrier_hz, spacing_hz, w, mr, mt, threads}, numerology);
  } catch (const error& e) {
    // The library names its fields (feature_config::num_taps); here they are arguments.
    std::string text = e.what();
    for (const auto& [field, argument] : argument_names()) {
      if (const auto at = text.find(field); at != std::string::npos) text.replace(at, field.size(), argument);
    }
    throw py::value_error(text);
  }
  const auto& extractor = *held;
  const std::size_t f = extractor.num_features();
  const std::vector<py::ssize_t> shape = per_tx ? std::vector<py::ssize_t>{static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(mt),
                                                                           static_cast<py::ssize_t>(extractor.features_per_tx())}
                                                : std::vector<py::ssize_t>{static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(f)};
  // out=: an array to write into (a loop's reused buffer: a fresh 16 MB array costs its page
  // faults on every call), else a new one.
  py::array_t<float> out;
  if (out_in) {
    const bool fits = py::isinstance<py::array_t<float, py::array::c_style>>(*out_in) && (out_in->flags() & py::array::c_style) &&
                      out_in->writeable() && shape_of(*out_in) == shape;
    if (!fits) {
      throw py::value_error(fmt::format("out: must be a writeable C-contiguous float32 array of shape ({}), got dtype {} shape ({})",
                                        fmt::join(shape, ", "), std::string(py::str(out_in->dtype())),
                                        shape_text(*out_in)));
    }
    out = py::reinterpret_borrow<py::array_t<float>>(*out_in);
    // The kernel reads the CSI while it writes the features: they must not share memory.
    const auto* c0 = reinterpret_cast<const char*>(csi.data());
    const auto* o0 = reinterpret_cast<const char*>(out.data());
    if (o0 < c0 + csi.nbytes() && c0 < o0 + out.nbytes()) throw py::value_error("out: shares memory with csi");
  } else {
    out = py::array_t<float>(shape);
  }
  py::array_t<bool> usable(static_cast<py::ssize_t>(n));
  const std::span<const cf32> in(csi.data(), n * static_cast<std::size_t>(w * mr * mt));
  const std::span<float> values(out.mutable_data(), n * f);
  const std::span<std::uint8_t> valid(reinterpret_cast<std::uint8_t*>(usable.mutable_data()), n);
  {
    const py::gil_scoped_release unlocked;
    extractor.extract(in, n, values, valid);
  }
  return py::make_tuple(out, usable);
}

}  // namespace

void add_features(py::module_& m) {
  m.def("features", &features, py::arg("csi"), py::arg("type") = "autocorr", py::arg("delay") = "ls", py::kw_only(),
        py::arg("taps") = 0, py::arg("first_tap") = 0, py::arg("per_tx") = false, py::arg("compact") = false,
        py::arg("used") = py::none(), py::arg("carrier_hz") = 5.21e9, py::arg("subcarrier_spacing_hz") = 312.5e3, py::arg("threads") = 1,
        py::arg("out") = py::none(),
        R"(CSI features of one AP (the paper's Eq. CSIfeatures), as `csipos features` computes them.

csi: complex64 [N, W, MR, MT], C-contiguous - N packets, W subcarriers (the FFT size: 64, 128,
     256 or 512; HE: 256 to 2048), MR receive and MT transmit antennas. Read in place, never copied.
type: "autocorr" (the paper's), "autocorr-freq" (offset-invariant) or "beamspace".
delay: "ls" (the paper's least-squares delay transform) or "ifft".
taps: delay taps C (0: the cyclic prefix - W/4, HE W/16, at most the trained tones - as
     `csipos features` takes a dataset's); first_tap: first tap of the delay window [samples].
per_tx: one vector per TX antenna, each normalised on its own; compact: the non-redundant half of
     the Hermitian autocorrelation.
used: the trained tones as array indices 0..W-1 (a dataset's /subcarriers_used, an import's
     "used"); default: the numerology's of W.
carrier_hz: carrier frequency [Hz]; subcarrier_spacing_hz: 312500 (VHT) or 78125 (HE-SU: an
     AX200/AX210's HE frames, `csipos simulate --format he`; an import's "subcarrier_spacing_hz");
threads: worker threads (the GIL is released meanwhile).
out: a float32 array of the result's shape to write into (a loop's reused buffer), else a new one.
The extractors of the last 4 option sets are kept, so a loop over batches builds one once.

Returns (features, usable): float32 [N, F] ([N, MT, F / MT] with per_tx) and bool [N]; a packet
whose CSI is all zero or not finite is not usable, and its features are 0.)");
}

}  // namespace csipos::python
