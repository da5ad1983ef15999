// SPDX-License-Identifier: MIT
// csipos._model: csipos.Model and csipos.Locator, the trained networks (model/), read from the
// checkpoint's Torch-free inference form (model/inference_model.h: BatchNorm folded, f32 or f16
// weights) and run as the deployed locator and the live agent run them: no LibTorch. A
// separate extension module, loaded on first use (python/csipos/__init__.py).
#include "bindings.h"
#include "csipos/core/error.h"
#include "csipos/core/fields.h"
#include "csipos/fusion/fuse.h"
#include "csipos/io/fusion_weights_file.h"
#include "csipos/model/inference_model.h"
#include "csipos/model/locator.h"

#include <nlohmann/json.hpp>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <map>
#include <mutex>
#include <memory>
#include <cmath>
#include <optional>

namespace py = pybind11;

namespace csipos::python {
namespace {

// A checkpoint's deployed form (model/inference_model.h), read without LibTorch, shared
// (read-only) by a Model and the Locators made from it.
using inference_ptr = std::shared_ptr<const model::inference_model>;

// A model::locator run on rows given as a dict. It owns the header its feature extractors point
// at, with has_valid set: rows' valid flags are read, and rows without them count as heard. It
// reuses its buffers, so calls take turns, whatever Python threads do.
class held_locator {
 public:
  held_locator(std::vector<inference_ptr> models, io::dataset_header header, const model::locator_config& config,
               std::optional<fusion::linear_fusion> nn = std::nullopt, std::vector<double> nn_covariance = {})
      : header_(std::make_unique<io::dataset_header>(std::move(header))) {
    header_->has_valid = true;
    locator_ = std::make_unique<model::locator>(std::move(models), *header_, config, std::move(nn), std::move(nn_covariance));
  }

  const io::dataset_header& header() const { return *header_; }
  std::size_t num_networks() const { return locator_->num_networks(); }

  /// run(locator, chunk) on the rows as one chunk, with the GIL released and the other callers
  /// waiting; not called for no rows. Returns the number of rows.
  template <typename Run>
  std::size_t on_rows(const py::dict& rows, Run&& run) {
    auto header = *header_;
    const auto a = row_arrays_of(rows, header, false);
    header.has_valid = true;
    const py::gil_scoped_release unlocked;
    const std::lock_guard one_at_a_time(mutex_);
    io::dataset_chunk chunk;
    copy_rows(a, header, 0, a.n, chunk);
    if (a.n > 0) run(*locator_, chunk);
    return a.n;
  }

 private:
  std::unique_ptr<io::dataset_header> header_;
  std::unique_ptr<model::locator> locator_;
  std::mutex mutex_;
};

model::locator_config locator_config_of(fusion::method method, double temperature, nn::weight_precision precision, int threads,
                                        model::stated_covariance covariance) {
  model::locator_config config;
  config.covariance = covariance;
  config.method = method;
  config.conflation.temperature = temperature;
  config.precision = precision;
  config.threads = threads;
  return config;
}

// The one-network locator Model.predict runs on rows, kept for the next call with the same
// header and options: building one (the LS operator, FFT plans, the folded weights) costs
// milliseconds, a notebook's loop may call predict packet by packet.
struct predict_locator {
  predict_locator(const inference_ptr& m, io::dataset_header h, nn::weight_precision p, int t, model::stated_covariance c)
      : header(h), precision(p), threads(t), covariance(c),
        one({m}, std::move(h), locator_config_of(fusion::method::averaging, 1.0, p, t, c)) {}
  // Compared with the next call's, as read from its dict (NumPy arrays or lists alike).
  io::dataset_header header;
  nn::weight_precision precision;
  int threads;
  model::stated_covariance covariance;
  held_locator one;
};

// csipos.Model: one checkpoint, shared (read-only) with the Locators made from it.
struct model_handle {
  inference_ptr m;
  std::string path;
  // The inference form per weight precision, made on first use.
  mutable std::map<nn::weight_precision, std::shared_ptr<const nn::dense_network>> dense;
  // Read and replaced with the GIL held; a call keeps its own reference while it runs.
  mutable std::shared_ptr<predict_locator> last_predict;

  const nn::dense_network& dense_for(nn::weight_precision p) const {
    auto& d = dense[p];
    if (!d) d = std::make_shared<const nn::dense_network>(m->network(p));
    return *d;
  }
  bool probmap() const { return m->spec.network.output == nn::output_kind::probmap; }
};

// The `csipos._core` Grid of a model's points, made through Python: the two modules share no
// C++ types.
py::object grid_object(const grid::grid& g) {
  if (g.points.empty()) return py::none();
  const auto k = static_cast<py::ssize_t>(g.size());
  py::array_t<double> points({k, static_cast<py::ssize_t>(g.num_dims)});
  std::copy(g.points.begin(), g.points.end(), points.mutable_data());
  return py::module_::import("csipos._core").attr("Grid").attr("_stored")(points, g.shape, g.origin_m, g.spacing_m);
}

py::object spec_dict(const model::model_spec& spec) {
  nlohmann::ordered_json j;
  json_field_writer writer(j);
  visit_fields(writer, spec);
  return py::module_::import("json").attr("loads")(j.dump());
}

py::dict report_dict(const model::model_card& m) {
  py::dict r;
  r["best_epoch"] = m.report.best_epoch;
  r["epochs"] = m.report.epochs.size();
  r["train_s"] = m.report.elapsed_s;
  r["num_train"] = m.report.num_train;
  r["num_validation"] = m.report.num_validation;
  r["precision"] = nn::to_string(m.report.precision);
  return r;
}

// A model's outputs [n, K or D] as the prediction's arrays: PMFs with their moments, or
// coordinates with zero variance; NaN in rows that are not usable.
py::dict prediction_dict(const model_handle& h, std::vector<float>&& out, std::vector<std::uint8_t>&& usable, std::size_t n,
                         model::stated_covariance covariance) {
  const auto& calibration = model::stated_calibration(*h.m, covariance);
  const auto& g = h.m->grid;
  const std::size_t d = static_cast<std::size_t>(h.probmap() ? g.num_dims : static_cast<int>(h.m->num_outputs()));
  const std::size_t k = h.probmap() ? g.size() : 0;
  std::vector<double> positions(n * d, std::nan("")), variance(n * d, std::nan(""));
  const std::size_t outputs = h.probmap() ? k : d;
  for (std::size_t i = 0; i < n; ++i) {
    // Features finite but so large the network's outputs overflow: no estimate either.
    const float* o = out.data() + i * outputs;
    if (usable[i] && !std::all_of(o, o + outputs, [](float v) { return std::isfinite(v); })) usable[i] = 0;
    if (!usable[i]) continue;
    const std::span<double> x(positions.data() + i * d, d), v(variance.data() + i * d, d);
    if (h.probmap()) {
      grid::map_moments(g, std::span<const float>(out.data() + i * k, k), x, v);
      eval::calibrate(calibration, v);
    } else {
      for (std::size_t j = 0; j < d; ++j) x[j] = out[i * d + j];
      std::fill(v.begin(), v.end(), 0.0);
    }
  }
  py::dict r;
  const auto rows_n = static_cast<py::ssize_t>(n);
  r["positions"] = owning_array(std::move(positions), {rows_n, static_cast<py::ssize_t>(d)});
  r["variance"] = owning_array(std::move(variance), {rows_n, static_cast<py::ssize_t>(d)});
  if (h.probmap()) r["maps"] = owning_array(std::move(out), {rows_n, static_cast<py::ssize_t>(k)});
  r["usable"] = owning_array(std::move(usable), {rows_n}).attr("view")("bool");
  return r;
}

py::dict predict(const model_handle& h, std::optional<py::dict> rows, std::optional<py::dict> header_dict, std::optional<py::array> features_in,
                 const std::string& precision_name, int threads, bool allow_mismatch, const std::string& covariance_name) {
  thread_count(py::int_(threads));  // in [1, 4 x cores], as --threads
  const auto covariance = model::stated_covariance_from_string(covariance_name);
  const auto precision = nn::weight_precision_from_string(precision_name);
  if (features_in) {
    if (rows || header_dict) throw py::value_error("give either rows and header, or features, not both");
    const auto& dense = h.dense_for(precision);
    const auto x = exact_array<float>(*features_in, "features", "[N, F]");
    if (x.ndim() != 2 || x.shape(1) != static_cast<py::ssize_t>(dense.num_features())) {
      throw py::value_error(fmt::format("features: must have shape (N, {}) (the model's features), got ({})", dense.num_features(), shape_text(x)));
    }
    const auto n = static_cast<std::size_t>(x.shape(0));
    std::vector<float> out(n * dense.num_outputs());
    // A row with a feature that is not finite is not usable (as a packet whose CSI is not finite).
    std::vector<std::uint8_t> usable(n, 1);
    const std::size_t f = dense.num_features();
    for (std::size_t i = 0; i < n; ++i) {
      const float* row = x.data() + i * f;
      usable[i] = std::all_of(row, row + f, [](float v) { return std::isfinite(v); }) ? 1 : 0;
    }
    {
      const py::gil_scoped_release unlocked;
      if (n > 0) dense.forward(std::span<const float>(x.data(), n * dense.num_features()), n, out, threads);
    }
    return prediction_dict(h, std::move(out), std::move(usable), n, covariance);
  }
  if (!rows || !header_dict) throw py::value_error("give rows (as csipos.Dataset.read returns them) and their header, or features [N, F]");
  // As csipos predict checks them: the model's OFDM grid and antennas (never allowed to differ),
  // and the room it was trained in (its positions' frame).
  auto header = header_from_dict(*header_dict);
  model::check_compatible(*h.m, header, "the rows' header");
  if (!allow_mismatch) model::check_same_room(*h.m, header, "the rows' header");
  auto one = h.last_predict;
  if (!one || one->precision != precision || one->threads != threads || one->covariance != covariance || !(one->header == header)) {
    // A one-network locator: the features and the inference form the deployed locator runs.
    one = std::make_shared<predict_locator>(h.m, std::move(header), precision, threads, covariance);
    h.last_predict = one;
  }
  model::locator::estimates e;
  const std::size_t n = one->one.on_rows(*rows, [&](model::locator& l, const io::dataset_chunk& chunk) { l.estimate(chunk, e, h.probmap()); });
  const std::size_t d = static_cast<std::size_t>(one->one.header().num_dims);
  py::dict r;
  std::vector<double> variance(n * d);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < d; ++j) {
      variance[i * d + j] = e.usable[i] ? e.covariances[(i * d + j) * d + j] : std::nan("");
      if (!e.usable[i]) e.means[i * d + j] = std::nan("");
    }
  }
  const auto rows_n = static_cast<py::ssize_t>(n), dd = static_cast<py::ssize_t>(d);
  r["positions"] = owning_array(std::move(e.means), {rows_n, dd});
  r["variance"] = owning_array(std::move(variance), {rows_n, dd});
  if (h.probmap()) r["maps"] = owning_array(std::move(e.maps), {rows_n, static_cast<py::ssize_t>(h.m->grid.size())});
  r["usable"] = owning_array(std::move(e.usable), {rows_n}).attr("view")("bool");
  return r;
}

// csipos.Locator: several networks fused, end to end from every AP's CSI.
class locator_handle {
 public:
  locator_handle(const std::vector<model_handle>& models, const py::dict& header_dict, const std::string& method, double temperature,
                 const std::string& precision, int threads, std::optional<std::filesystem::path> nn_weights, bool allow_mismatch,
                 const std::string& covariance)
      : held_(make(models, checked_room(models, header_from_dict(header_dict), allow_mismatch), method, temperature, precision, threads,
                   std::move(nn_weights), model::stated_covariance_from_string(covariance))) {}

  py::dict locate(const py::dict& rows) {
    const std::size_t d = static_cast<std::size_t>(held_->header().num_dims);
    std::vector<double> x, v;
    const std::size_t n = held_->on_rows(rows, [&](model::locator& l, const io::dataset_chunk& chunk) {
      x.resize(chunk.num_samples * d);
      v.resize(chunk.num_samples * d);
      l.locate(chunk, x, v);
    });
    py::dict r;
    r["positions"] = owning_array(std::move(x), {static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(d)});
    r["variance"] = owning_array(std::move(v), {static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(d)});
    return r;
  }

  std::size_t num_networks() const { return held_->num_networks(); }

 private:
  // The header, once every network was trained in its room (unless the caller allows others).
  static io::dataset_header checked_room(const std::vector<model_handle>& models, io::dataset_header header, bool allow_mismatch) {
    for (std::size_t i = 0; i < models.size(); ++i) {
      model::check_compatible(*models[i].m, header, "the Locator's header");
      if (!allow_mismatch) model::check_same_room(*models[i].m, header, "the Locator's header");
      for (std::size_t j = 0; j < i; ++j) {
        if (models[j].m == models[i].m || (models[i].m->content_checksum != 0 && models[j].m->content_checksum == models[i].m->content_checksum)) {
          throw py::value_error(fmt::format("models {} and {} are the same network ('{}'): each is one receiver's, once", j, i, models[i].path));
        }
      }
    }
    return header;
  }

  static std::unique_ptr<held_locator> make(const std::vector<model_handle>& models, io::dataset_header header, const std::string& method,
                                            double temperature, const std::string& precision, int threads,
                                            std::optional<std::filesystem::path> nn_weights, model::stated_covariance covariance) {
    thread_count(py::int_(threads));  // in [1, 4 x cores], as --threads
    const auto config = locator_config_of(fusion::method_from_string(method), temperature, nn::weight_precision_from_string(precision), threads,
                                          covariance);
    if (config.method != fusion::method::probability_conflation && temperature != 1.0) {
      throw py::value_error(fmt::format("temperature tempers probability conflation: it is for method 'prob', not '{}'", method));
    }
    // Checked here, named as the argument (the locator would name conflation_config::temperature).
    if (!(temperature > 0.0) || !std::isfinite(temperature)) throw py::value_error(fmt::format("temperature = {}; must be finite and > 0", temperature));
    // The conflations multiply or weigh each receiver's evidence: seeds of one (AP, TX) would
    // count it twice, as if another AP agreed (averaging and NN fusion's weights count nothing twice).
    if (fusion::weighs_evidence(config.method)) {
      for (std::size_t i = 0; i < models.size(); ++i) {
        for (std::size_t j = 0; j < i; ++j) {
          const auto& a = models[j].m->spec.input;
          const auto& b = models[i].m->spec.input;
          if (a.stacked() || b.stacked()) continue;
          const auto ra = pipeline::named_selection(a, header, "the Locator's header").receiver();
          const auto rb = pipeline::named_selection(b, header, "the Locator's header").receiver();
          if (ra && rb && *ra == *rb) {
            throw py::value_error(fmt::format("models {} ('{}') and {} ('{}') are both networks of {}: {} would count one receiver's "
                                              "evidence twice", j, models[j].path, i, models[i].path, label(*ra), method));
          }
        }
      }
    }
    std::vector<inference_ptr> shared;
    for (const auto& m : models) shared.push_back(m.m);
    std::optional<fusion::linear_fusion> nn;
    std::vector<double> nn_covariance;  // the fixes' covariance: the layer's error on its held-out rows
    if (config.method == fusion::method::nn_fusion) {
      if (!nn_weights) throw py::value_error("method 'nn' needs nn_weights: the file csipos fuse --method nn --save-weights writes");
      std::tie(nn, nn_covariance) = nn_layer(nn_weights->string(), models, header);
    } else if (nn_weights) {
      throw py::value_error(fmt::format("nn_weights is for method 'nn', not '{}'", method));
    }
    return std::make_unique<held_locator>(std::move(shared), std::move(header), config, std::move(nn), std::move(nn_covariance));
  }

  // NN fusion's trained layer and its error covariance, its slots checked against the networks'
  // order: map b of the layer is network b's receiver (its AP as the header names it, its TX antenna).
  static std::pair<fusion::linear_fusion, std::vector<double>> nn_layer(const std::string& path, const std::vector<model_handle>& models,
                                                                        const io::dataset_header& header) {
    auto [w, layer] = read_nn_layer(path);
    if (w.slots.size() != models.size()) {
      throw py::value_error(fmt::format("'{}': the NN fusion layer fuses {} maps, the Locator has {} networks", path, w.slots.size(), models.size()));
    }
    for (std::size_t b = 0; b < models.size(); ++b) {
      const auto& in = models[b].m->spec.input;
      if (in.stacked()) throw py::value_error(fmt::format("network {} ('{}'): NN fusion needs networks of one AP each", b, models[b].path));
      const auto slot = pipeline::named_selection(in, header, "the Locator's header").receiver().value();
      if (slot != w.slots[b]) {
        throw py::value_error(fmt::format("network {} ('{}') is {}, but map {} of the NN fusion layer '{}' is {}: give the networks in the layer's order",
                                          b, models[b].path, label(slot), b, path, label(w.slots[b])));
      }
    }
    return {std::move(layer), std::move(w.residual_covariance)};
  }

  std::unique_ptr<held_locator> held_;
};

}  // namespace
}  // namespace csipos::python

namespace py = pybind11;
using namespace csipos::python;

PYBIND11_MODULE(_model, m) {
  m.doc() = "csipos._model: trained networks (csipos.Model, csipos.Locator); loads LibTorch";
  register_error_translator();

  py::class_<model_handle>(m, "Model", R"(A trained positioning network (a `csipos train` checkpoint, docs/training.md).

Model.load(path) reads it (LibTorch); predict() then runs the Torch-free inference form, as the
deployed locator does. m.spec: everything that defines it (the dict of the checkpoint's
metadata: features, ap, tx, network, training, grid, targets, augmentation); m.output: "probmap"
or "coords"; m.grid: its csipos.Grid (probmap models; None otherwise); m.num_features.)")
      .def_static(
          "load",
          [](const std::filesystem::path& path) {
            inference_ptr loaded;
            {
              const py::gil_scoped_release unlocked;
              loaded = std::make_shared<const csipos::model::inference_model>(csipos::model::load_inference_model(path));
            }
            return model_handle{std::move(loaded), path.string(), {}, {}};
          },
          py::arg("path"), "Reads a checkpoint written by `csipos train`; ValueError naming the file when it is not one.")
      .def_property_readonly("path", [](const model_handle& h) { return h.path; })
      .def_property_readonly("spec", [](const model_handle& h) { return spec_dict(h.m->spec); })
      .def_property_readonly("output", [](const model_handle& h) { return csipos::nn::to_string(h.m->spec.network.output); })
      .def_property_readonly("grid", [](const model_handle& h) { return grid_object(h.m->grid); })
      .def_property_readonly("num_features", [](const model_handle& h) { return h.m->num_features(); })
      .def_property_readonly("report", [](const model_handle& h) { return report_dict(*h.m); },
                             "How it was trained: best_epoch, epochs, train_s, num_train, num_validation, precision (f32 or bf16).")
      .def_property_readonly(
          "calibration",
          [](const model_handle& h) {
            const auto& c = h.m->calibration;
            py::dict d;
            d["variance_scale"] = c.variance_scale;
            d["num_rows"] = c.num_rows;
            d["rows"] = h.m->calibration_rows;
            d["level_scales"] = c.level_scales;
            d["raw_covered"] = c.raw_covered;
            d["gaussian_covered"] = c.gaussian_covered;
            d["calibrated_covered"] = c.calibrated_covered;
            return d;
          },
          "The covariance calibration fitted on the rows held back from training: variance_scale (1: none), level_scales (the "
          "calibrated 50 / 90 / 95 % ellipses as factors on the map's own; empty: none), num_rows (0: none fitted), rows "
          "(the held-back dataset rows as [first, end) ranges, flat; empty: none), raw_covered, gaussian_covered and calibrated_covered (the shares of those "
          "rows inside the map's, the calibrated covariance's and the calibrated 50 / 90 / 95 % ellipses).")
      .def("predict", &predict, py::arg("rows") = py::none(), py::arg("header") = py::none(), py::kw_only(), py::arg("features") = py::none(),
           py::arg("precision") = "f32", py::arg("threads") = 1, py::arg("allow_mismatch") = false,
           py::arg("covariance") = "calibrated",
           R"(The network's estimates, from CSI or from its features.

rows, header: every AP's CSI as csipos.Dataset.read or csipos.simulate gives the rows, with their
header (the model reads its AP and TX antennas and computes its features, as `csipos predict`
does); or features: float32 [N, F], C-contiguous, the model's own features (num_features).
precision: "f32" or "f16" weights (half the memory traffic); threads >= 1 (the GIL is released).
allow_mismatch: predict on rows whose header names another scenario or target area than the
model was trained in (refused otherwise, as by csipos predict).
covariance: "calibrated" (the map's variance times the model's calibration, m.calibration) or
"raw" (the map's own, as `csipos predict --raw-covariance`).

Returns {"positions": [N, D] [m], "variance": [N, D] per-axis [m^2] (0 for coordinate networks),
"maps": float32 [N, K] (probmap models), "usable": bool [N]}. Rows it cannot use (the AP did not
hear the packet, zero CSI, a feature that is not finite) are NaN with usable False. Equal to `csipos predict` to within float
rounding (the inference form folds BatchNorm into the weights).)")
      .def("__repr__", [](const model_handle& h) {
        return fmt::format("csipos.Model('{}': {}, {} features -> {} outputs)", h.path, csipos::nn::to_string(h.m->spec.network.output),
                           h.m->num_features(), h.m->num_outputs());
      });

  py::class_<locator_handle>(m, "Locator", R"(Deployed positioning, end to end: every AP's CSI -> each network -> fusion -> position.

Locator(models, header, method="gauss", temperature=1.0, precision="f32", threads=2,
nn_weights=None): models: csipos.Model objects (shared, not copied); header: the rows' dataset
header (csipos.Dataset.header); method: "avg", "gauss", "prob", "gauss-full" or "nn" (with
nn_weights, the file `csipos fuse --method nn --save-weights` writes; the models in its slots'
order); temperature: prob's T; covariance: "calibrated" (each network's calibrated covariance,
what it fuses and states) or "raw" (the maps' own). The networks run the Torch-free inference form, as
model/locator.h does for a central processor.)")
      .def(py::init<const std::vector<model_handle>&, const py::dict&, const std::string&, double, const std::string&, int,
                    std::optional<std::filesystem::path>, bool, const std::string&>(),
           py::arg("models"), py::arg("header"), py::kw_only(), py::arg("method") = "gauss", py::arg("temperature") = 1.0,
           py::arg("precision") = "f32", py::arg("threads") = 2, py::arg("nn_weights") = py::none(), py::arg("allow_mismatch") = false,
           py::arg("covariance") = "calibrated")
      .def_property_readonly("num_networks", &locator_handle::num_networks)
      .def("locate", &locator_handle::locate, py::arg("rows"),
           R"(Positions of the rows (the dict csipos.Dataset.read gives: every AP's CSI):
{"positions": [N, D] [m], "variance": [N, D] per-axis [m^2]}; NaN where a network could not use
the row, or whose valid flag (rows["valid"], per AP) says its AP did not hear it. The GIL is
released; calls from several threads take turns (the locator reuses its buffers).)");
}
