// SPDX-License-Identifier: MIT
#include "csipos/io/dataset.h"

#include "csipos/core/check.h"
#include "csipos/core/error.h"
#include "csipos/core/names.h"
#include "csipos/core/units.h"
#include "csipos/core/vector_clones.h"
#include "hdf5_support_impl.h"
#include "raw_rows_impl.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cstdint>
#include <cmath>
#include <limits>
#include <optional>
#include <span>
#include <system_error>

namespace csipos::io {
namespace {

constexpr const char* format_name = "csipos-dataset";

std::size_t csi_row_size(const dataset_header& h, std::size_t ap) {
  return static_cast<std::size_t>(h.numerology.num_subcarriers) *
         static_cast<std::size_t>(h.aps[ap].num_rx) * static_cast<std::size_t>(h.aps[ap].num_tx);
}

// HDF5 chunk height giving roughly 1 MiB per chunk of the largest AP's CSI.
hsize_t default_chunk_rows(const dataset_header& h) {
  std::size_t row_bytes = 1;
  for (std::size_t b = 0; b < h.aps.size(); ++b) {
    row_bytes = std::max(row_bytes, csi_row_size(h, b) * sizeof(cf32));
  }
  return std::clamp<hsize_t>((1u << 20) / row_bytes, 1, 4096);
}

// The first value of `v` that is NaN or infinite, if any. Blocks of 1,024 are screened with
// a branch-free test that vectorises - an exponent of all ones, exactly NaN and +-Inf, compared
// as IEEE bits and or-ed over the block (three instructions per vector, SSE2's own) - and only
// a block that fails is searched: checking every value of the CSI read costs a fraction of
// copying it, not a branch per value.
CSIPOS_VECTOR_CLONES std::optional<std::size_t> first_non_finite(std::span<const float> v) {
  constexpr std::size_t block = 1024;
  constexpr std::uint32_t exponent = 0x7f800000u;
  for (std::size_t start = 0; start < v.size(); start += block) {
    const std::size_t stop = std::min(v.size(), start + block);
    std::uint32_t any = 0;
    for (std::size_t i = start; i < stop; ++i) {
      any |= static_cast<std::uint32_t>((std::bit_cast<std::uint32_t>(v[i]) & exponent) == exponent);
    }
    if (any == 0) [[likely]] continue;
    for (std::size_t i = start; i < stop; ++i) {
      if (!std::isfinite(v[i])) return i;
    }
  }
  return std::nullopt;
}

}  // namespace

std::string ap_name(const dataset_header& h, std::size_t b) {
  return h.aps[b].name.empty() ? fmt::format("AP{}", b + 1) : h.aps[b].name;
}

bool is_ap_index_text(const std::string& ap) {
  return !ap.empty() && std::all_of(ap.begin(), ap.end(), [](char c) { return c >= '0' && c <= '9'; });
}

std::size_t ap_index(const dataset_header& h, const std::string& ap, const std::string& file) {
  if (is_ap_index_text(ap)) {  // digits are an index, never a name (names of digits are refused)
    std::size_t index = 0;
    const auto [end, ec] = std::from_chars(ap.data(), ap.data() + ap.size(), index);
    if (ec == std::errc{} && index < h.aps.size()) return index;
  } else {
    std::optional<std::size_t> found;
    for (std::size_t b = 0; b < h.aps.size(); ++b) {
      if (ap_name(h, b) != ap) continue;
      if (found) {
        raise("AP '{}' is ambiguous: '{}' has APs {} and {} of that name; name it by its index (--ap {})", ap, file, *found, b,
              *found);
      }
      found = b;
    }
    if (found) return *found;
  }
  std::vector<std::string> names;
  for (std::size_t b = 0; b < h.aps.size(); ++b) names.push_back(fmt::format("'{}'", ap_name(h, b)));
  raise("AP '{}' does not exist: '{}' has APs {} (or their indices 0..{})", ap, file, fmt::join(names, ", "), h.aps.size() - 1);
}

bool other_scenario(const std::string& a, const std::string& b) { return !a.empty() && !b.empty() && a != b; }

bool other_area(const std::vector<double>& min_a_m, const std::vector<double>& max_a_m, const std::vector<double>& min_b_m,
                const std::vector<double>& max_b_m) {
  return !min_a_m.empty() && !min_b_m.empty() && (min_a_m != min_b_m || max_a_m != max_b_m);
}

void validate(const dataset_header& h) {
  validate(h.numerology);
  if (h.num_dims != 2 && h.num_dims != 3) {
    raise("dataset_header::num_dims = {}; must be 2 or 3", h.num_dims);
  }
  if (h.aps.empty()) raise("dataset_header::aps is empty; a dataset needs at least one AP");
  for (std::size_t b = 0; b < h.aps.size(); ++b) {
    const auto& ap = h.aps[b];
    if (ap.num_rx < 1 || ap.num_rx > 64) {
      raise("dataset_header::aps[{}].num_rx = {}; must be in [1, 64]", b, ap.num_rx);
    }
    if (ap.num_tx < 1 || ap.num_tx > 64) {
      raise("dataset_header::aps[{}].num_tx = {}; must be in [1, 64]", b, ap.num_tx);
    }
    if (!ap.name.empty() && !valid_name(ap.name)) {
      raise("dataset_header::aps[{}].name = '{}'; must be 1..64 printable characters without '/', '+', '#' or spaces (the name an agent "
            "publishes under)", b, ap.name);
    }
    if (is_ap_index_text(ap_name(h, b))) {
      raise("dataset_header::aps[{}].name = '{}'; a name of digits only would read as an AP index", b, ap_name(h, b));
    }
    for (std::size_t c = 0; c < b; ++c) {
      if (ap_name(h, c) == ap_name(h, b)) raise("dataset_header::aps[{}] and aps[{}] are both named '{}'; names identify APs", c, b, ap_name(h, b));
    }
    if (ap.position_m) {
      for (const double v : *ap.position_m) {
        if (!(std::abs(v) <= max_position_m)) {
          raise("dataset_header::aps[{}].position_m = [{}]; coordinates are finite and within {:g} m (leave it out when unknown)", b,
                fmt::join(*ap.position_m, ", "), max_position_m);
        }
      }
    }
  }
  const bool has_area = !h.area_min_m.empty() || !h.area_max_m.empty();
  if (has_area) {
    if (h.area_min_m.size() != static_cast<std::size_t>(h.num_dims) ||
        h.area_max_m.size() != static_cast<std::size_t>(h.num_dims)) {
      raise("dataset_header::area_min_m/area_max_m must both have num_dims = {} values",
            h.num_dims);
    }
    for (int d = 0; d < h.num_dims; ++d) {
      if (!(h.area_min_m[d] < h.area_max_m[d])) {
        raise("dataset_header::area_min_m[{}] = {} must be < area_max_m[{}] = {}", d,
              h.area_min_m[d], d, h.area_max_m[d]);
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Writer

struct dataset_writer::impl {
  std::filesystem::path path;
  dataset_header header;
  std::vector<bool> trained;  // [W]
  std::unique_ptr<hdf5::partial_file> out;
  H5::DataSet positions, time_s;
  std::vector<H5::DataSet> csi, valid;
  std::size_t rows = 0;
};

dataset_writer::dataset_writer(std::filesystem::path path, const dataset_header& header,
                               std::size_t chunk_rows)
    : impl_(std::make_unique<impl>()) {
  hdf5::silence_library_errors();
  validate(header);
  auto& s = *impl_;
  s.path = std::move(path);
  s.header = header;
  s.trained.assign(static_cast<std::size_t>(header.numerology.num_subcarriers), false);
  for (int i : header.numerology.used_subcarriers) s.trained[static_cast<std::size_t>(i)] = true;
  const hsize_t chunk = chunk_rows > 0 ? chunk_rows : default_chunk_rows(header);
  const auto& n = header.numerology;
  s.out = std::make_unique<hdf5::partial_file>(s.path);
  H5::H5File& file = s.out->file();
  try {
    hdf5::write_attribute(file, "format", std::string(format_name));
    hdf5::write_attribute(file, "version", std::int64_t{dataset_format_version});
    hdf5::write_attribute(file, "carrier_hz", n.carrier_hz);
    hdf5::write_attribute(file, "bandwidth_hz", n.bandwidth_hz);
    hdf5::write_attribute(file, "num_subcarriers", std::int64_t{n.num_subcarriers});
    hdf5::write_attribute(file, "subcarrier_spacing_hz", n.subcarrier_spacing_hz);
    hdf5::write_attribute(file, "cp_length", std::int64_t{n.cp_length});
    if (!header.scenario.empty()) hdf5::write_attribute(file, "scenario", header.scenario);
    hdf5::write_attribute(file, "created_by",
                          header.created_by.empty() ? std::string("csipos") : header.created_by);
    if (!header.area_min_m.empty()) {
      hdf5::write_attribute(file, "area_min_m", header.area_min_m);
      hdf5::write_attribute(file, "area_max_m", header.area_max_m);
    }
    const hsize_t num_used = n.used_subcarriers.size();
    H5::DataSet used = file.createDataSet("subcarriers_used", H5::PredType::STD_I32LE,
                                            H5::DataSpace(1, &num_used),
                                            hdf5::untimed_dataset_properties());
    used.write(n.used_subcarriers.data(), H5::PredType::NATIVE_INT);

    H5::Group root = file.openGroup("/");
    s.positions = hdf5::create_extendible(root, "positions", H5::PredType::IEEE_F64LE,
                                          {static_cast<hsize_t>(header.num_dims)}, chunk * 16);
    if (header.has_time) {
      s.time_s = hdf5::create_extendible(root, "time_s", H5::PredType::IEEE_F64LE, {}, chunk * 16);
    }
    H5::Group aps = hdf5::create_untimed_group(root, "ap");
    for (std::size_t b = 0; b < header.aps.size(); ++b) {
      const auto& ap = header.aps[b];
      H5::Group g = hdf5::create_untimed_group(aps, std::to_string(b));
      hdf5::write_attribute(g, "name", ap_name(header, b));
      hdf5::write_attribute(g, "num_rx", std::int64_t{ap.num_rx});
      hdf5::write_attribute(g, "num_tx", std::int64_t{ap.num_tx});
      if (ap.position_m) {
        hdf5::write_attribute(g, "position_m",
                              std::vector<double>(ap.position_m->begin(), ap.position_m->end()));
      }
      s.csi.push_back(hdf5::create_extendible(
          g, "csi", hdf5::complex64_type(),
          {static_cast<hsize_t>(n.num_subcarriers), static_cast<hsize_t>(ap.num_rx),
           static_cast<hsize_t>(ap.num_tx)},
          chunk));
      if (header.has_valid) {
        s.valid.push_back(
            hdf5::create_extendible(g, "valid", H5::PredType::STD_U8LE, {}, chunk * 16));
      }
    }
  } catch (const H5::Exception& e) {
    raise("cannot create '{}': {}", s.path.string(), hdf5::describe(e));
  }
}

dataset_writer::~dataset_writer() = default;

void dataset_writer::append(const dataset_chunk& chunk) {
  auto& s = *impl_;
  CSIPOS_CHECK(!s.out->committed(), "append after commit");
  const auto& h = s.header;
  const std::size_t n = chunk.num_samples;
  const auto where = [&] { return fmt::format("cannot write '{}'", s.path.string()); };
  if (chunk.positions.size() != n * static_cast<std::size_t>(h.num_dims)) {
    raise("{}: positions has {} values, expected {} x {}", where(), chunk.positions.size(), n,
          h.num_dims);
  }
  for (std::size_t i = 0; i < chunk.positions.size(); ++i) {
    if (!std::isfinite(chunk.positions[i])) {
      raise("{}: position of row {} is not finite", where(), s.rows + i / h.num_dims);
    }
    if (std::abs(chunk.positions[i]) > max_position_m) {
      raise("{}: position of row {} has a coordinate of {:g} m; beyond {:g} m it is no place on a floor plan", where(), s.rows + i / h.num_dims,
            chunk.positions[i], max_position_m);
    }
  }
  if (h.has_time && chunk.time_s.size() != n) {
    raise("{}: time_s has {} values, expected {}", where(), chunk.time_s.size(), n);
  }
  for (std::size_t i = 0; h.has_time && i < n; ++i) {  // times order rows and align captures: a NaN silently breaks both
    if (!std::isfinite(chunk.time_s[i])) raise("{}: time of row {} is not finite", where(), s.rows + i);
  }
  if (chunk.csi.size() != h.aps.size()) {
    raise("{}: chunk has CSI of {} APs, expected {}", where(), chunk.csi.size(), h.aps.size());
  }
  if (h.has_valid && chunk.valid.size() != h.aps.size()) {
    raise("{}: chunk has valid flags of {} APs, expected {}", where(), chunk.valid.size(),
          h.aps.size());
  }
  const std::size_t num_subcarriers = static_cast<std::size_t>(h.numerology.num_subcarriers);
  std::vector<cf32> row_block;
  try {
    for (std::size_t b = 0; b < h.aps.size(); ++b) {
      const std::size_t row = csi_row_size(h, b);
      if (chunk.csi[b].size() != n * row) {
        raise("{}: AP {} CSI has {} values, expected {} x {}", where(), b, chunk.csi[b].size(), n,
              row);
      }
      if (h.has_valid && chunk.valid[b].size() != n) {
        raise("{}: AP {} valid has {} values, expected {}", where(), b, chunk.valid[b].size(), n);
      }
      // Zero the untrained tones (the format stores them as 0) and refuse non-finite values.
      row_block.assign(chunk.csi[b].begin(), chunk.csi[b].end());
      const std::size_t per_tone = row / num_subcarriers;
      for (std::size_t i = 0; i < row_block.size(); ++i) {
        const std::size_t tone = (i % row) / per_tone;
        if (!s.trained[tone]) {
          row_block[i] = 0.0f;
        } else if (!std::isfinite(row_block[i].real()) || !std::isfinite(row_block[i].imag())) {
          raise("{}: AP {} CSI of row {} is not finite", where(), b, s.rows + i / row);
        }
      }
      hdf5::append_rows(s.csi[b], hdf5::complex64_type(), row_block.data(), n);
      if (h.has_valid) {
        hdf5::append_rows(s.valid[b], H5::PredType::NATIVE_UINT8, chunk.valid[b].data(), n);
      }
    }
    hdf5::append_rows(s.positions, H5::PredType::NATIVE_DOUBLE, chunk.positions.data(), n);
    if (h.has_time) hdf5::append_rows(s.time_s, H5::PredType::NATIVE_DOUBLE, chunk.time_s.data(), n);
  } catch (const H5::Exception& e) {
    raise("{}: {}", where(), hdf5::describe(e));
  }
  s.rows += n;
}

std::size_t dataset_writer::num_samples() const { return impl_->rows; }

void dataset_writer::commit() {
  auto& s = *impl_;
  CSIPOS_CHECK(!s.out->committed(), "commit twice");
  // Datasets must be closed before the file: drop our handles first.
  s.positions = {};
  s.time_s = {};
  s.csi.clear();
  s.valid.clear();
  s.out->commit();
}

// ---------------------------------------------------------------------------------------------
// Reader

struct dataset_reader::impl {
  std::filesystem::path path;
  dataset_header header;
  std::size_t rows = 0;
  H5::H5File file;
  H5::DataSet positions, time_s;
  std::vector<H5::DataSet> csi, valid;
  // The file's descriptor (hdf5::raw_descriptor) and per AP where its CSI rows lie, for copying
  // them without HDF5; -1 or nullopt where HDF5 reads them.
  int descriptor = -1;
  std::vector<std::optional<hdf5::raw_rows>> csi_rows;

  std::string where() const { return fmt::format("cannot read '{}'", path.string()); }
};

namespace {

void expect_dims(const H5::DataSet& dataset, const std::string& name,
                 const std::vector<hsize_t>& expected, const std::string& where) {
  const auto dims = hdf5::dims_of(dataset);
  auto text = [](const std::vector<hsize_t>& d) { return fmt::format("[{}]", fmt::join(d, ", ")); };
  if (dims != expected) {
    raise("{}: {} has shape {}, expected {}", where, name, text(dims), text(expected));
  }
}

}  // namespace

dataset_reader::dataset_reader(std::filesystem::path path) : impl_(std::make_unique<impl>()) {
  hdf5::silence_library_errors();
  auto& s = *impl_;
  s.path = std::move(path);
  const std::string where = s.where();
  auto& h = s.header;
  try {
    hdf5::check_input_file(s.path, where);
    s.file = H5::H5File(s.path.string(), H5F_ACC_RDONLY);
    const std::string format = hdf5::read_string_attribute(s.file, "format", where);
    if (format != format_name) {
      raise("{}: attribute 'format' is '{}', expected '{}'", where, format, format_name);
    }
    const auto version = hdf5::read_integer_attribute(s.file, "version", where);
    if (version != dataset_format_version) {
      raise("{}: dataset version {} is not supported (this build reads version {})", where,
            version, dataset_format_version);
    }
    auto& n = h.numerology;
    n.carrier_hz = hdf5::read_double_attribute(s.file, "carrier_hz", where);
    n.bandwidth_hz = hdf5::read_double_attribute(s.file, "bandwidth_hz", where);
    n.num_subcarriers =
        static_cast<int>(hdf5::read_integer_attribute(s.file, "num_subcarriers", where));
    n.subcarrier_spacing_hz = hdf5::read_double_attribute(s.file, "subcarrier_spacing_hz", where);
    n.cp_length = static_cast<int>(hdf5::read_integer_attribute(s.file, "cp_length", where));
    h.created_by = hdf5::read_string_attribute(s.file, "created_by", where);
    if (s.file.attrExists("scenario")) {
      h.scenario = hdf5::read_string_attribute(s.file, "scenario", where);
    }
    if (!s.file.nameExists("subcarriers_used")) raise("{}: missing /subcarriers_used", where);
    const H5::DataSet used = s.file.openDataSet("subcarriers_used");
    const auto used_dims = hdf5::dims_of(used);
    if (used_dims.size() != 1 || used.getTypeClass() != H5T_INTEGER) {
      raise("{}: /subcarriers_used must be a 1-D integer array", where);
    }
    n.used_subcarriers.resize(used_dims[0]);
    if (used_dims[0] > 0) used.read(n.used_subcarriers.data(), H5::PredType::NATIVE_INT);
    try {
      validate(n);
    } catch (const error& e) {
      raise("{}: {}", where, e.what());
    }

    if (!s.file.nameExists("positions")) raise("{}: missing /positions", where);
    s.positions = s.file.openDataSet("positions");
    const auto pos_dims = hdf5::dims_of(s.positions);
    if (pos_dims.size() != 2 || (pos_dims[1] != 2 && pos_dims[1] != 3) ||
        s.positions.getTypeClass() != H5T_FLOAT) {
      raise("{}: /positions must be a float array [N, 2] or [N, 3]", where);
    }
    s.rows = pos_dims[0];
    h.num_dims = static_cast<int>(pos_dims[1]);
    if (s.file.attrExists("area_min_m") || s.file.attrExists("area_max_m")) {
      h.area_min_m = hdf5::read_double_array_attribute(s.file, "area_min_m", where);
      h.area_max_m = hdf5::read_double_array_attribute(s.file, "area_max_m", where);
    }
    if (s.file.nameExists("time_s")) {
      s.time_s = s.file.openDataSet("time_s");
      expect_dims(s.time_s, "/time_s", {s.rows}, where);
      h.has_time = true;
    }

    if (!s.file.nameExists("ap")) raise("{}: missing group /ap", where);
    const H5::Group aps = s.file.openGroup("ap");
    const hsize_t num_aps = aps.getNumObjs();
    if (num_aps == 0) raise("{}: /ap has no access points", where);
    for (hsize_t b = 0; b < num_aps; ++b) {
      const std::string name = std::to_string(b);
      if (!aps.nameExists(name)) {
        raise("{}: /ap must hold groups 0..{}, but /ap/{} is missing", where, num_aps - 1, b);
      }
      const H5::Group g = aps.openGroup(name);
      const std::string ap_where = fmt::format("{}: /ap/{}", where, b);
      ap_info ap;
      ap.name = hdf5::read_string_attribute(g, "name", ap_where);
      if (!ap.name.empty() && !valid_name(ap.name)) {
        raise("{}: name '{}' is not 1..64 printable characters without '/', '+', '#' or spaces", ap_where, ap.name);
      }
      ap.num_rx = static_cast<int>(hdf5::read_integer_attribute(g, "num_rx", ap_where));
      ap.num_tx = static_cast<int>(hdf5::read_integer_attribute(g, "num_tx", ap_where));
      if (g.attrExists("position_m")) {
        const auto p = hdf5::read_double_array_attribute(g, "position_m", ap_where);
        if (p.size() != 3) raise("{}: attribute 'position_m' must have 3 values", ap_where);
        ap.position_m = std::array<double, 3>{p[0], p[1], p[2]};
      }
      if (ap.num_rx < 1 || ap.num_rx > 64 || ap.num_tx < 1 || ap.num_tx > 64) {
        raise("{}: num_rx = {}, num_tx = {}; each must be in [1, 64]", ap_where, ap.num_rx,
              ap.num_tx);
      }
      if (!g.nameExists("csi")) raise("{}/csi is missing", ap_where);
      H5::DataSet csi = g.openDataSet("csi", hdf5::uncached_access_if_unfiltered(g, "csi"));
      if (!hdf5::is_complex_compound(csi.getDataType())) {
        raise("{}/csi must be complex (an h5py compound {{r, i}} of floats)", ap_where);
      }
      expect_dims(csi, "/ap/" + name + "/csi",
                  {s.rows, static_cast<hsize_t>(n.num_subcarriers),
                   static_cast<hsize_t>(ap.num_rx), static_cast<hsize_t>(ap.num_tx)},
                  where);
      s.csi.push_back(csi);
      const bool ap_has_valid = g.nameExists("valid");
      if (b > 0 && ap_has_valid != h.has_valid) {
        raise("{}: /ap/{}/valid must exist for every AP or for none", where, b);
      }
      h.has_valid = ap_has_valid;
      if (ap_has_valid) {
        H5::DataSet valid = g.openDataSet("valid");
        expect_dims(valid, "/ap/" + name + "/valid", {s.rows}, where);
        if (valid.getTypeClass() != H5T_INTEGER) raise("{}/valid must be uint8", ap_where);
        s.valid.push_back(valid);
      }
      h.aps.push_back(std::move(ap));
    }
    s.descriptor = hdf5::raw_descriptor(s.file);
    for (const auto& csi : s.csi) {
      s.csi_rows.push_back(s.descriptor >= 0 ? hdf5::raw_rows::probe(csi, hdf5::complex64_type()) : std::nullopt);
    }
  } catch (const H5::Exception& e) {
    raise("{}: {}", where, hdf5::describe(e));
  }
}

dataset_reader::~dataset_reader() = default;
dataset_reader::dataset_reader(dataset_reader&&) noexcept = default;
dataset_reader& dataset_reader::operator=(dataset_reader&&) noexcept = default;

const dataset_header& dataset_reader::header() const { return impl_->header; }
std::size_t dataset_reader::num_samples() const { return impl_->rows; }
const std::filesystem::path& dataset_reader::path() const { return impl_->path; }

dataset_chunk dataset_reader::read(std::size_t first, std::size_t count) const {
  dataset_chunk c;
  read_into(first, count, c);
  return c;
}

void dataset_reader::read_into(std::size_t first, std::size_t count, dataset_chunk& c) const {
  std::mutex unshared;
  read_into(first, count, c, unshared);
}

void dataset_reader::read_into(std::size_t first, std::size_t count, dataset_chunk& c, std::mutex& hdf5_calls) const {
  const auto& s = *impl_;
  const auto& h = s.header;
  CSIPOS_CHECK(first <= s.rows, "first row {} beyond {} rows", first, s.rows);
  count = std::min(count, s.rows - first);
  // Every element below is overwritten by the read: resizing only, no zero-fill of reused memory.
  c.num_samples = count;
  c.positions.resize(count * static_cast<std::size_t>(h.num_dims));
  c.time_s.resize(h.has_time ? count : 0);
  c.csi.resize(h.aps.size());
  c.valid.resize(h.has_valid ? h.aps.size() : 0);
  for (std::size_t b = 0; b < h.aps.size(); ++b) {
    c.csi[b].resize(count * csi_row_size(h, b));
    if (h.has_valid) c.valid[b].resize(count);
  }
  // Per AP, the file ranges of its CSI rows, copied below once the lock is let go; empty where
  // HDF5 read them.
  std::vector<std::vector<hdf5::file_range>> raw(h.aps.size());
  std::unique_lock lock(hdf5_calls);  // let go before the copies
  try {
    hdf5::read_rows(s.positions, H5::PredType::NATIVE_DOUBLE, c.positions.data(), first, count);
    if (h.has_time) {
      hdf5::read_rows(s.time_s, H5::PredType::NATIVE_DOUBLE, c.time_s.data(), first, count);
    }
    for (std::size_t b = 0; b < h.aps.size(); ++b) {
      if (!(s.csi_rows[b] && s.csi_rows[b]->ranges(first, count, raw[b]))) {
        raw[b].clear();
        hdf5::read_rows(s.csi[b], hdf5::complex64_type(), c.csi[b].data(), first, count);
      }
      if (h.has_valid) {
        hdf5::read_rows(s.valid[b], H5::PredType::NATIVE_UINT8, c.valid[b].data(), first, count);
      }
    }
  } catch (const H5::Exception& e) {
    raise("{}: {}", s.where(), hdf5::describe(e));  // describe() walks HDF5's error stack: still locked
  }
  lock.unlock();
  for (std::size_t b = 0; b < h.aps.size(); ++b) {
    if (raw[b].empty()) continue;
    if (const auto why = hdf5::read_ranges(s.descriptor, raw[b], std::as_writable_bytes(std::span(c.csi[b])))) {
      raise("{}: /ap/{}/csi rows {}..{}: {}", s.where(), b, first, first + count - 1, *why);
    }
  }
  for (std::size_t i = 0; i < c.positions.size(); ++i) {
    if (!std::isfinite(c.positions[i])) {
      raise("{}: /positions row {} is not finite", s.where(), first + i / h.num_dims);
    }
    if (std::abs(c.positions[i]) > max_position_m) {
      raise("{}: /positions row {} has a coordinate of {:g} m; beyond {:g} m it is no place on a floor plan", s.where(), first + i / h.num_dims,
            c.positions[i], max_position_m);
    }
  }
  for (std::size_t b = 0; b < h.aps.size(); ++b) {
    const std::size_t row = csi_row_size(h, b);
    const auto& csi = c.csi[b];
    if (const auto i = first_non_finite(std::span<const float>(reinterpret_cast<const float*>(csi.data()), 2 * csi.size()))) [[unlikely]] {
      raise("{}: /ap/{}/csi row {} has a non-finite value (NaN or Inf)", s.where(), b, first + *i / 2 / row);
    }
  }
}

std::vector<double> dataset_reader::read_positions() const {
  const auto& s = *impl_;
  std::vector<double> positions(s.rows * static_cast<std::size_t>(s.header.num_dims));
  try {
    hdf5::read_rows(s.positions, H5::PredType::NATIVE_DOUBLE, positions.data(), 0, s.rows);
  } catch (const H5::Exception& e) {
    raise("{}: {}", s.where(), hdf5::describe(e));
  }
  return positions;
}

std::vector<double> dataset_reader::read_times() const {
  const auto& s = *impl_;
  std::vector<double> t(s.header.has_time ? s.rows : 0);
  if (t.empty()) return t;
  try {
    hdf5::read_rows(s.time_s, H5::PredType::NATIVE_DOUBLE, t.data(), 0, s.rows);
  } catch (const H5::Exception& e) {
    raise("{}: {}", s.where(), hdf5::describe(e));
  }
  return t;
}

std::vector<std::uint8_t> dataset_reader::read_valid(std::size_t ap) const {
  const auto& s = *impl_;
  CSIPOS_CHECK(ap < s.header.aps.size());
  std::vector<std::uint8_t> v(s.header.has_valid ? s.rows : 0);
  if (v.empty()) return v;
  try {
    hdf5::read_rows(s.valid[ap], H5::PredType::NATIVE_UINT8, v.data(), 0, s.rows);
  } catch (const H5::Exception& e) {
    raise("{}: {}", s.where(), hdf5::describe(e));
  }
  return v;
}

}  // namespace csipos::io
