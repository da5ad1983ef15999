// SPDX-License-Identifier: MIT
#include "csipos/io/fusion_weights_file.h"

#include "csipos/core/covariance_check.h"
#include "csipos/core/error.h"
#include "content_digest_impl.h"
#include "hdf5_support_impl.h"

#include <algorithm>
#include <cmath>
#include <set>

namespace csipos::io {
namespace {

constexpr const char* format_name = "csipos-fusion-weights";


// The rules a file must satisfy, for the writer (a bug: never write a file the reader refuses)
// and the reader (a damaged or hand-made file); `where` names the file.
void check_shapes(const fusion_weights_file& w, const std::string& where) {
  if (w.num_dims != 2 && w.num_dims != 3) raise("{}: D = {}; must be 2 or 3", where, w.num_dims);
  const auto d = static_cast<std::size_t>(w.num_dims);
  if (w.slots.empty()) raise("{}: no maps (/slot is empty)", where);
  if (w.grid_points.empty() || w.grid_points.size() % d != 0) raise("{}: /grid_points must be [K, {}] with K >= 1", where, d);
  const std::size_t k = w.num_grid_points(), b = w.slots.size();
  if (w.weights.size() != d * b * k) raise("{}: /weights has {} values; must be [D, B' K] = [{}, {}]", where, w.weights.size(), d, b * k);
  if (w.residual_covariance.size() != d * d) raise("{}: /residual_covariance must be [{}, {}]", where, d, d);
  std::set<receiver_id> seen;
  for (std::size_t i = 0; i < b; ++i) {
    const auto& s = w.slots[i];
    if (s.ap.empty()) raise("{}: /slot/{} has no AP name", where, i);
    if (s.tx && (*s.tx < 0 || *s.tx > 255)) raise("{}: /slot/{} tx = {}; must be a TX antenna index 0..255 or -1 (all)", where, i, *s.tx);
    if (!seen.insert(s).second) raise("{}: /slot/{} ({}) appears twice", where, i, label(s));
  }
  for (const auto& [name, values] : {std::pair{"weights", &w.weights}, {"grid_points", &w.grid_points}, {"residual_covariance", &w.residual_covariance}}) {
    for (std::size_t i = 0; i < values->size(); ++i) {
      if (!std::isfinite((*values)[i])) raise("{}: /{} value {} is {}", where, name, i, (*values)[i]);
    }
  }
  const auto& c = w.residual_covariance;
  if (!symmetric(c, w.num_dims)) raise("{}: /residual_covariance is not symmetric", where);
  if (!positive_semidefinite(c, w.num_dims)) raise("{}: /residual_covariance is not positive semi-definite", where);
}

std::vector<double> read_2d(const H5::H5File& f, const char* name, const std::string& where, std::vector<hsize_t>& dims) {
  if (!f.nameExists(name)) raise("{}: missing /{}", where, name);
  const H5::DataSet s = f.openDataSet(name);
  dims = hdf5::dims_of(s);
  if (dims.size() != 2) raise("{}: /{} must be 2-D", where, name);
  std::vector<double> out(dims[0] * dims[1]);
  if (!out.empty()) s.read(out.data(), H5::PredType::NATIVE_DOUBLE);
  return out;
}

// Every attribute and array, in one order (the xxh3_64 attribute).
std::string digest_of(const fusion_weights_file& w) {
  content_digest d;
  d.add(w.source);
  d.add(w.source_fingerprint);
  for (const std::int64_t v : {std::int64_t{w.fingerprint_version}, static_cast<std::int64_t>(w.num_fit_rows), std::int64_t{w.best_epoch},
                               std::int64_t{w.num_dims}}) {
    d.add_int(v);
  }
  d.add_double(w.averaging_mde_m);
  d.add_double(w.validation_mde_m);
  d.add_values(w.weights);
  d.add_values(w.grid_points);
  d.add_values(w.residual_covariance);
  for (const auto& slot : w.slots) {
    d.add(slot.ap);
    d.add_int(slot.tx.value_or(-1));
  }
  return d.hex();
}

}  // namespace

void write_fusion_weights_file(const std::filesystem::path& path, const fusion_weights_file& w) {
  hdf5::silence_library_errors();
  check_shapes(w, fmt::format("cannot write '{}'", path.string()));
  const auto d = static_cast<hsize_t>(w.num_dims);
  hdf5::partial_file out(path);
  H5::H5File& f = out.file();
  try {
    hdf5::write_attribute(f, "format", std::string(format_name));
    hdf5::write_attribute(f, "version", std::int64_t{1});
    hdf5::write_attribute(f, "source", w.source);
    hdf5::write_attribute(f, "source_fingerprint", w.source_fingerprint);
    hdf5::write_attribute(f, "fingerprint_version", std::int64_t{w.fingerprint_version});
    hdf5::write_attribute(f, "num_fit_rows", static_cast<std::int64_t>(w.num_fit_rows));
    hdf5::write_attribute(f, "best_epoch", std::int64_t{w.best_epoch});
    hdf5::write_attribute(f, "averaging_mde_m", w.averaging_mde_m);
    hdf5::write_attribute(f, "validation_mde_m", w.validation_mde_m);
    hdf5::write_attribute(f, "xxh3_64", digest_of(w));
    hdf5::write_2d(f, "weights", H5::PredType::IEEE_F64LE, H5::PredType::NATIVE_DOUBLE, w.weights.data(), d, w.weights.size() / d);
    hdf5::write_2d(f, "grid_points", H5::PredType::IEEE_F64LE, H5::PredType::NATIVE_DOUBLE, w.grid_points.data(), w.num_grid_points(), d);
    hdf5::write_2d(f, "residual_covariance", H5::PredType::IEEE_F64LE, H5::PredType::NATIVE_DOUBLE, w.residual_covariance.data(), d, d);
    H5::Group slots = hdf5::create_untimed_group(f, "slot");
    for (std::size_t b = 0; b < w.slots.size(); ++b) {
      H5::Group g = hdf5::create_untimed_group(slots, std::to_string(b));
      hdf5::write_attribute(g, "ap", w.slots[b].ap);
      hdf5::write_attribute(g, "tx", std::int64_t{w.slots[b].tx.value_or(-1)});
    }
  } catch (const H5::Exception& e) {
    raise("cannot write '{}': {}", path.string(), hdf5::describe(e));
  }
  out.commit();
}

fusion_weights_file read_fusion_weights_file(const std::filesystem::path& path) {
  hdf5::silence_library_errors();
  const std::string where = fmt::format("cannot read '{}'", path.string());
  fusion_weights_file w;
  try {
    hdf5::check_input_file(path, where);
    const H5::H5File f(path.string(), H5F_ACC_RDONLY);
    if (!f.attrExists("format") || hdf5::read_string_attribute(f, "format", where) != format_name) {
      raise("{}: not a csipos NN fusion weights file (attribute 'format' is not '{}')", where, format_name);
    }
    if (const auto v = hdf5::read_integer_attribute(f, "version", where); v != 1) raise("{}: version {}; this csipos reads version 1", where, v);
    w.source = hdf5::read_string_attribute(f, "source", where);
    w.source_fingerprint = hdf5::read_string_attribute(f, "source_fingerprint", where);
    w.fingerprint_version = checked_fingerprint_version(
        f.attrExists("fingerprint_version") ? std::optional(hdf5::read_integer_attribute(f, "fingerprint_version", where)) : std::nullopt, where);
    w.num_fit_rows = static_cast<std::size_t>(hdf5::read_integer_attribute(f, "num_fit_rows", where));
    w.best_epoch = static_cast<int>(hdf5::read_integer_attribute(f, "best_epoch", where));
    w.averaging_mde_m = hdf5::read_double_attribute(f, "averaging_mde_m", where);
    w.validation_mde_m = hdf5::read_double_attribute(f, "validation_mde_m", where);
    std::vector<hsize_t> wd, gd, cd;
    w.weights = read_2d(f, "weights", where, wd);
    w.grid_points = read_2d(f, "grid_points", where, gd);
    w.residual_covariance = read_2d(f, "residual_covariance", where, cd);
    if (gd[1] != 2 && gd[1] != 3) raise("{}: /grid_points must be [K, 2] or [K, 3]", where);
    w.num_dims = static_cast<int>(gd[1]);
    if (wd[0] != gd[1] || cd[0] != gd[1] || cd[1] != gd[1]) raise("{}: /weights, /grid_points and /residual_covariance disagree on D", where);
    if (!f.nameExists("slot")) raise("{}: missing group /slot", where);
    const H5::Group slots = f.openGroup("slot");
    for (hsize_t b = 0; b < slots.getNumObjs(); ++b) {
      const std::string name = std::to_string(b);
      if (!slots.nameExists(name)) raise("{}: /slot has {} members but no /slot/{}", where, slots.getNumObjs(), name);
      const H5::Group g = slots.openGroup(name);
      const auto tx = hdf5::read_integer_attribute(g, "tx", where + " /slot/" + name);
      if (tx < -1 || tx > 255) raise("{}: /slot/{} tx = {}; must be a TX antenna index 0..255 or -1 (all)", where, name, tx);
      w.slots.push_back({.ap = hdf5::read_string_attribute(g, "ap", where + " /slot/" + name),
                         .tx = tx < 0 ? std::nullopt : std::optional<int>(static_cast<int>(tx))});
    }
    check_shapes(w, where);  // a file of the wrong shape says which, before it says "damaged"
    if (f.attrExists("xxh3_64") && hdf5::read_string_attribute(f, "xxh3_64", where) != digest_of(w)) {  // absent before it
      raise("{}: its attributes or arrays do not match their checksum (xxh3_64): the file is damaged", where);
    }
  } catch (const H5::Exception& e) {
    raise("{}: {}", where, hdf5::describe(e));
  }
  return w;
}

}  // namespace csipos::io
