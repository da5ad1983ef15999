// SPDX-License-Identifier: MIT
#include "csipos/io/feature_file.h"

#include "csipos/core/check.h"
#include "csipos/core/error.h"
#include "content_digest_impl.h"
#include "hdf5_support_impl.h"

namespace csipos::io {

namespace {

// The file's checksum (attribute xxh3_64): the header's fields and num_dropped, then the digests
// of the three arrays (each hashed as it streams in, so a writer never holds them).
std::string digest_of(const feature_file_header& h, std::size_t num_dropped, const content_digest& features,
                      const content_digest& positions, const content_digest& rows) {
  content_digest d;
  for (const auto* text : {&h.type, &h.delay, &h.source, &h.source_fingerprint}) d.add(*text);
  for (const int v : {h.cp_length, h.first_tap, h.num_rx, h.num_tx, h.ap, h.per_tx ? 1 : 0, h.compact ? 1 : 0, h.fingerprint_version, h.num_dims}) {
    d.add_int(v);
  }
  for (const auto r : h.row_shape) d.add_int(static_cast<std::int64_t>(r));
  d.add_int(static_cast<std::int64_t>(num_dropped));
  for (const auto* part : {&features, &positions, &rows}) d.add_int(static_cast<std::int64_t>(part->value()));
  return d.hex();
}

}  // namespace

struct feature_writer::impl {
  std::filesystem::path path;
  feature_file_header header;
  std::size_t row_size = 1, rows = 0;
  std::unique_ptr<hdf5::partial_file> out;
  H5::DataSet features, positions, source_rows;
  content_digest features_digest, positions_digest, rows_digest;
};

feature_writer::feature_writer(std::filesystem::path path, const feature_file_header& header)
    : impl_(std::make_unique<impl>()) {
  hdf5::silence_library_errors();
  auto& s = *impl_;
  s.path = std::move(path);
  s.header = header;
  CSIPOS_CHECK(!header.row_shape.empty());
  for (auto d : header.row_shape) s.row_size *= d;
  s.out = std::make_unique<hdf5::partial_file>(s.path);
  H5::H5File& file = s.out->file();
  try {
    hdf5::write_attribute(file, "format", std::string("csipos-features"));
    hdf5::write_attribute(file, "version", std::int64_t{1});
    hdf5::write_attribute(file, "type", header.type);
    hdf5::write_attribute(file, "delay", header.delay);
    hdf5::write_attribute(file, "cp_length", std::int64_t{header.cp_length});
    hdf5::write_attribute(file, "first_tap", std::int64_t{header.first_tap});
    hdf5::write_attribute(file, "num_rx", std::int64_t{header.num_rx});
    hdf5::write_attribute(file, "num_tx", std::int64_t{header.num_tx});
    hdf5::write_attribute(file, "ap", std::int64_t{header.ap});
    hdf5::write_attribute(file, "per_tx", std::int64_t{header.per_tx ? 1 : 0});
    hdf5::write_attribute(file, "compact", std::int64_t{header.compact ? 1 : 0});
    hdf5::write_attribute(file, "source", header.source);
    hdf5::write_attribute(file, "source_fingerprint", header.source_fingerprint);
    hdf5::write_attribute(file, "fingerprint_version", std::int64_t{header.fingerprint_version});
    H5::Group root = file.openGroup("/");
    std::vector<hsize_t> row_dims(header.row_shape.begin(), header.row_shape.end());
    const hsize_t chunk = std::max<hsize_t>(1, (1u << 20) / (s.row_size * sizeof(float)));
    s.features = hdf5::create_extendible(root, "features", H5::PredType::IEEE_F32LE, row_dims, chunk, hdf5::uncached_access());
    s.positions = hdf5::create_extendible(root, "positions", H5::PredType::IEEE_F64LE,
                                          {static_cast<hsize_t>(header.num_dims)}, 4096);
    s.source_rows = hdf5::create_extendible(root, "source_row", H5::PredType::STD_I64LE, {}, 4096);
  } catch (const H5::Exception& e) {
    raise("cannot create '{}': {}", s.path.string(), hdf5::describe(e));
  }
}

feature_writer::~feature_writer() = default;

void feature_writer::append(std::size_t n, std::span<const float> features,
                            std::span<const double> positions,
                            std::span<const std::int64_t> source_rows) {
  auto& s = *impl_;
  CSIPOS_CHECK_EQ(features.size(), n * s.row_size);
  CSIPOS_CHECK_EQ(positions.size(), n * static_cast<std::size_t>(s.header.num_dims));
  CSIPOS_CHECK_EQ(source_rows.size(), n);
  try {
    hdf5::append_rows(s.features, H5::PredType::NATIVE_FLOAT, features.data(), n);
    hdf5::append_rows(s.positions, H5::PredType::NATIVE_DOUBLE, positions.data(), n);
    hdf5::append_rows(s.source_rows, H5::PredType::NATIVE_INT64, source_rows.data(), n);
    s.features_digest.add_values(features);
    s.positions_digest.add_values(positions);
    s.rows_digest.add_values(source_rows);
  } catch (const H5::Exception& e) {
    raise("cannot write '{}': {}", s.path.string(), hdf5::describe(e));
  }
  s.rows += n;
}

std::size_t feature_writer::num_rows() const { return impl_->rows; }

void feature_writer::commit(std::size_t num_dropped) {
  auto& s = *impl_;
  try {
    hdf5::write_attribute(s.out->file(), "num_dropped", static_cast<std::int64_t>(num_dropped));
    hdf5::write_attribute(s.out->file(), "xxh3_64", digest_of(s.header, num_dropped, s.features_digest, s.positions_digest, s.rows_digest));
  } catch (const H5::Exception& e) {
    raise("cannot write '{}': {}", s.path.string(), hdf5::describe(e));
  }
  s.features = {};
  s.positions = {};
  s.source_rows = {};
  s.out->commit();
}

feature_file read_feature_file(const std::filesystem::path& path) {
  hdf5::silence_library_errors();
  const std::string where = fmt::format("cannot read '{}'", path.string());
  feature_file out;
  auto& h = out.header;
  try {
    hdf5::check_input_file(path, where);
    H5::H5File file(path.string(), H5F_ACC_RDONLY);
    if (hdf5::read_string_attribute(file, "format", where) != "csipos-features") {
      raise("{}: not a csipos features file (attribute 'format')", where);
    }
    h.type = hdf5::read_string_attribute(file, "type", where);
    h.delay = hdf5::read_string_attribute(file, "delay", where);
    h.cp_length = static_cast<int>(hdf5::read_integer_attribute(file, "cp_length", where));
    h.first_tap = static_cast<int>(hdf5::read_integer_attribute(file, "first_tap", where));
    h.num_rx = static_cast<int>(hdf5::read_integer_attribute(file, "num_rx", where));
    h.num_tx = static_cast<int>(hdf5::read_integer_attribute(file, "num_tx", where));
    h.ap = static_cast<int>(hdf5::read_integer_attribute(file, "ap", where));
    h.per_tx = hdf5::read_integer_attribute(file, "per_tx", where) != 0;
    h.compact = hdf5::read_integer_attribute(file, "compact", where) != 0;
    h.source = hdf5::read_string_attribute(file, "source", where);
    if (file.attrExists("source_fingerprint")) h.source_fingerprint = hdf5::read_string_attribute(file, "source_fingerprint", where);
    h.fingerprint_version = checked_fingerprint_version(
        file.attrExists("fingerprint_version") ? std::optional(hdf5::read_integer_attribute(file, "fingerprint_version", where)) : std::nullopt,
        where);
    out.num_dropped = static_cast<std::size_t>(hdf5::read_integer_attribute(file, "num_dropped", where));
    const H5::DataSet features = file.openDataSet("features");
    const H5::DataSet positions = file.openDataSet("positions");
    const H5::DataSet source_rows = file.openDataSet("source_row");
    const auto fd = hdf5::dims_of(features), pd = hdf5::dims_of(positions);
    if (fd.size() < 2 || pd.size() != 2 || pd[0] != fd[0] || hdf5::dims_of(source_rows) != std::vector<hsize_t>{fd[0]}) {
      raise("{}: /features, /positions and /source_row disagree in rows", where);
    }
    out.num_rows = fd[0];
    h.num_dims = static_cast<int>(pd[1]);
    h.row_shape.assign(fd.begin() + 1, fd.end());
    std::size_t row = 1;
    for (auto d : h.row_shape) row *= d;
    out.features.resize(out.num_rows * row);
    out.positions.resize(out.num_rows * pd[1]);
    out.source_rows.resize(out.num_rows);
    hdf5::read_rows(features, H5::PredType::NATIVE_FLOAT, out.features.data(), 0, out.num_rows);
    hdf5::read_rows(positions, H5::PredType::NATIVE_DOUBLE, out.positions.data(), 0, out.num_rows);
    hdf5::read_rows(source_rows, H5::PredType::NATIVE_INT64, out.source_rows.data(), 0, out.num_rows);
    if (file.attrExists("xxh3_64")) {  // files written before the checksum have none
      content_digest f, p, r;
      f.add_values(out.features);
      p.add_values(out.positions);
      r.add_values(out.source_rows);
      if (hdf5::read_string_attribute(file, "xxh3_64", where) != digest_of(h, out.num_dropped, f, p, r)) {
        raise("{}: its attributes or arrays do not match their checksum (xxh3_64): the file is damaged", where);
      }
    }
  } catch (const H5::Exception& e) {
    raise("{}: {}", where, hdf5::describe(e));
  }
  return out;
}

}  // namespace csipos::io
