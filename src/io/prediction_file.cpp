// SPDX-License-Identifier: MIT
#include "csipos/io/prediction_file.h"

#include "csipos/core/check.h"
#include "csipos/core/error.h"
#include "content_digest_impl.h"
#include "hdf5_support_impl.h"

#include <cmath>
#include <span>

namespace csipos::io {

namespace {

// Every attribute and array a reader uses, in one order (the xxh3_64 attribute).
std::string digest_of(const prediction_file& p) {
  content_digest d;
  for (const auto* text : {&p.method, &p.model, &p.source, &p.source_fingerprint}) d.add(*text);
  d.add_int(p.fingerprint_version);
  d.add_int(static_cast<std::int64_t>(p.num_dropped));
  d.add(p.receiver ? p.receiver->ap : std::string("-"));
  d.add_int(p.receiver ? p.receiver->tx.value_or(-1) : -2);
  d.add_int(p.num_dims);
  d.add_values(p.positions_est);
  d.add_values(p.variance);
  d.add_values(p.probmaps);
  d.add_values(p.grid_points);
  d.add_values(p.source_rows);
  // Added after the checksum: hashed only when not 1, so files written before it still match.
  if (p.variance_scale != 1.0) d.add_values(std::span<const double>(&p.variance_scale, 1));
  if (p.held_back) d.add("held_back");
  return d.hex();
}

}  // namespace

void write_prediction_file(const std::filesystem::path& path, const prediction_file& p) {
  hdf5::silence_library_errors();
  const auto d = static_cast<std::size_t>(p.num_dims);
  CSIPOS_CHECK_EQ(p.positions_est.size(), p.num_rows * d);
  CSIPOS_CHECK_EQ(p.source_rows.size(), p.num_rows);
  CSIPOS_CHECK(p.variance.empty() || p.variance.size() == p.num_rows * d);
  CSIPOS_CHECK(p.probmaps.empty() || p.probmaps.size() == p.num_rows * p.num_grid_points);
  hdf5::partial_file out(path);
  H5::H5File& f = out.file();
  try {
    hdf5::write_attribute(f, "format", std::string("csipos-predictions"));
    hdf5::write_attribute(f, "version", std::int64_t{1});
    hdf5::write_attribute(f, "method", p.method);
    hdf5::write_attribute(f, "model", p.model);
    hdf5::write_attribute(f, "source", p.source);
    hdf5::write_attribute(f, "source_fingerprint", p.source_fingerprint);
    hdf5::write_attribute(f, "fingerprint_version", std::int64_t{p.fingerprint_version});
    hdf5::write_attribute(f, "num_dropped", static_cast<std::int64_t>(p.num_dropped));
    hdf5::write_attribute(f, "xxh3_64", digest_of(p));
    if (p.variance_scale != 1.0) hdf5::write_attribute(f, "variance_scale", p.variance_scale);
    if (p.held_back) hdf5::write_attribute(f, "held_back", std::int64_t{1});
    if (p.receiver) {
      hdf5::write_attribute(f, "ap", p.receiver->ap);
      hdf5::write_attribute(f, "tx", std::int64_t{p.receiver->tx.value_or(-1)});
    }
    hdf5::write_2d(f, "positions_est", H5::PredType::IEEE_F64LE, H5::PredType::NATIVE_DOUBLE,
             p.positions_est.data(), p.num_rows, d);
    const hsize_t n = p.num_rows;
    f.createDataSet("source_row", H5::PredType::STD_I64LE, H5::DataSpace(1, &n), hdf5::untimed_dataset_properties())
        .write(p.source_rows.data(), H5::PredType::NATIVE_INT64);
    if (!p.variance.empty()) {
      hdf5::write_2d(f, "variance", H5::PredType::IEEE_F64LE, H5::PredType::NATIVE_DOUBLE, p.variance.data(), n, d);
    }
    if (!p.probmaps.empty()) {
      hdf5::write_2d(f, "probmaps", H5::PredType::IEEE_F32LE, H5::PredType::NATIVE_FLOAT, p.probmaps.data(), n,
               p.num_grid_points);
      hdf5::write_2d(f, "grid_points", H5::PredType::IEEE_F64LE, H5::PredType::NATIVE_DOUBLE, p.grid_points.data(),
               p.num_grid_points, d);
    }
  } catch (const H5::Exception& e) {
    raise("cannot write '{}': {}", path.string(), hdf5::describe(e));
  }
  out.commit();
}

prediction_file read_prediction_file(const std::filesystem::path& path) {
  hdf5::silence_library_errors();
  const std::string where = fmt::format("cannot read '{}'", path.string());
  prediction_file p;
  try {
    hdf5::check_input_file(path, where);
    H5::H5File f(path.string(), H5F_ACC_RDONLY);
    if (!f.attrExists("format") || hdf5::read_string_attribute(f, "format", where) != "csipos-predictions") {
      raise("{}: not a csipos predictions file (attribute 'format')", where);
    }
    p.method = hdf5::read_string_attribute(f, "method", where);
    p.model = hdf5::read_string_attribute(f, "model", where);
    p.source = hdf5::read_string_attribute(f, "source", where);
    if (f.attrExists("source_fingerprint")) p.source_fingerprint = hdf5::read_string_attribute(f, "source_fingerprint", where);
    p.fingerprint_version = checked_fingerprint_version(
        f.attrExists("fingerprint_version") ? std::optional(hdf5::read_integer_attribute(f, "fingerprint_version", where)) : std::nullopt, where);
    p.num_dropped = static_cast<std::size_t>(hdf5::read_integer_attribute(f, "num_dropped", where));
    if (f.attrExists("variance_scale")) {
      p.variance_scale = hdf5::read_double_attribute(f, "variance_scale", where);
      if (!(p.variance_scale > 0) || !std::isfinite(p.variance_scale)) {
        raise("{}: attribute 'variance_scale' = {}; must be a finite factor > 0", where, p.variance_scale);
      }
    }
    if (f.attrExists("held_back")) {
      const auto held = hdf5::read_integer_attribute(f, "held_back", where);
      if (held != 0 && held != 1) raise("{}: attribute 'held_back' = {}; must be 0 or 1", where, held);
      p.held_back = held == 1;
    }
    if (f.attrExists("ap")) {
      receiver_id r{.ap = hdf5::read_string_attribute(f, "ap", where), .tx = std::nullopt};
      const auto tx = hdf5::read_integer_attribute(f, "tx", where);
      if (tx < -1 || tx > 255) raise("{}: attribute 'tx' = {}; must be a TX antenna index 0..255 or -1 (all)", where, tx);
      if (tx >= 0) r.tx = static_cast<int>(tx);
      if (r.ap.empty()) raise("{}: attribute 'ap' is empty; it names the network's AP", where);
      p.receiver = std::move(r);
    }
    const H5::DataSet pos = f.openDataSet("positions_est");
    const auto pd = hdf5::dims_of(pos);
    if (pd.size() != 2 || (pd[1] != 2 && pd[1] != 3)) raise("{}: /positions_est must be [N, 2] or [N, 3]", where);
    p.num_rows = pd[0];
    p.num_dims = static_cast<int>(pd[1]);
    p.positions_est.resize(pd[0] * pd[1]);
    if (p.num_rows) pos.read(p.positions_est.data(), H5::PredType::NATIVE_DOUBLE);
    const H5::DataSet rows = f.openDataSet("source_row");
    if (hdf5::dims_of(rows) != std::vector<hsize_t>{pd[0]}) raise("{}: /source_row must have N = {} rows", where, pd[0]);
    p.source_rows.resize(p.num_rows);
    if (p.num_rows) rows.read(p.source_rows.data(), H5::PredType::NATIVE_INT64);
    if (f.nameExists("variance")) {
      const H5::DataSet v = f.openDataSet("variance");
      if (hdf5::dims_of(v) != pd) raise("{}: /variance must match /positions_est", where);
      p.variance.resize(p.positions_est.size());
      if (p.num_rows) v.read(p.variance.data(), H5::PredType::NATIVE_DOUBLE);
    }
    if (f.nameExists("probmaps")) {
      const H5::DataSet m = f.openDataSet("probmaps"), g = f.openDataSet("grid_points");
      const auto md = hdf5::dims_of(m), gd = hdf5::dims_of(g);
      if (md.size() != 2 || md[0] != pd[0] || gd.size() != 2 || gd[0] != md[1] || gd[1] != pd[1]) {
        raise("{}: /probmaps [N, K] and /grid_points [K, D] disagree", where);
      }
      p.num_grid_points = md[1];
      p.probmaps.resize(md[0] * md[1]);
      p.grid_points.resize(gd[0] * gd[1]);
      if (p.num_rows) m.read(p.probmaps.data(), H5::PredType::NATIVE_FLOAT);
      g.read(p.grid_points.data(), H5::PredType::NATIVE_DOUBLE);
    }
    // Files written before the checksum have none: read as they are.
    if (f.attrExists("xxh3_64") && hdf5::read_string_attribute(f, "xxh3_64", where) != digest_of(p)) {
      raise("{}: its attributes or arrays do not match their checksum (xxh3_64): the file is damaged", where);
    }
  } catch (const H5::Exception& e) {
    raise("{}: {}", where, hdf5::describe(e));
  }
  return p;
}

}  // namespace csipos::io
