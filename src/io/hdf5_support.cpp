// SPDX-License-Identifier: MIT
#include "hdf5_support_impl.h"

#include "csipos/core/error.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <mutex>
#include <system_error>

namespace csipos::io::hdf5 {
namespace {

herr_t keep_innermost(unsigned n, const H5E_error2_t* entry, void* client) {
  auto* text = static_cast<std::string*>(client);
  if (n == 0 && entry->desc != nullptr) *text = entry->desc;
  return 0;
}

}  // namespace

void silence_library_errors() {
  // Debian's HDF5 is the thread-safe build: the default error stack, and whether it prints, is
  // each thread's own (every worker of pipeline::stream_features reads and writes too).
  thread_local bool silenced = false;
  if (silenced) return;
  H5::Exception::dontPrint();
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  silenced = true;
}

std::string describe(const H5::Exception& e) {
  std::string text;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, keep_innermost, &text);
  H5Eclear2(H5E_DEFAULT);
  if (text.empty()) text = e.getDetailMsg();
  // A system call's failure comes as "file read failed: time = ..., errno = 21, error message =
  // 'Is a directory', buf = ..." over two lines: the system's message is the reason.
  const std::string marker = "error message = '";
  if (const auto at = text.find(marker); at != std::string::npos) {
    const auto from = at + marker.size();
    const auto to = text.find('\'', from);
    return text.substr(from, to == std::string::npos ? std::string::npos : to - from);
  }
  return text.substr(0, text.find('\n'));
}

void check_input_file(const std::filesystem::path& path, const std::string& where) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) raise("{}: no such file", where);
  if (std::filesystem::is_directory(path, ec)) raise("{}: is a directory, not a file", where);
  // Before anything opens it: opening a FIFO blocks until a writer comes.
  if (!std::filesystem::is_regular_file(path, ec)) raise("{}: not a regular file (a device, pipe or socket)", where);
  if (::access(path.c_str(), R_OK) != 0) raise("{}: {}", where, std::strerror(errno));
  if (H5::H5File::isHdf5(path.string()) <= 0) raise("{}: not an HDF5 file", where);
}

const H5::CompType& complex64_type() {
  static const H5::CompType type = [] {
    H5::CompType t(sizeof(cf32));
    t.insertMember("r", 0, H5::PredType::NATIVE_FLOAT);
    t.insertMember("i", sizeof(float), H5::PredType::NATIVE_FLOAT);
    return t;
  }();
  return type;
}

bool is_complex_compound(const H5::DataType& type) {
  if (type.getClass() != H5T_COMPOUND) return false;
  const H5::CompType compound(type.getId());
  if (compound.getNmembers() != 2) return false;
  for (int m = 0; m < 2; ++m) {
    if (compound.getMemberClass(static_cast<unsigned>(m)) != H5T_FLOAT) return false;
  }
  return compound.getMemberName(0) == "r" && compound.getMemberName(1) == "i";
}

namespace {

H5::Attribute recreate(H5::H5Object& object, const std::string& name, const H5::DataType& type,
                       const H5::DataSpace& space) {
  if (object.attrExists(name)) object.removeAttr(name);
  return object.createAttribute(name, type, space);
}

H5::Attribute open_attribute(const H5::H5Object& object, const std::string& name,
                             const std::string& where) {
  if (!object.attrExists(name)) raise("{}: missing attribute '{}'", where, name);
  return object.openAttribute(name);
}

}  // namespace

void write_attribute(H5::H5Object& object, const std::string& name, double value) {
  recreate(object, name, H5::PredType::NATIVE_DOUBLE, H5::DataSpace(H5S_SCALAR))
      .write(H5::PredType::NATIVE_DOUBLE, &value);
}

void write_attribute(H5::H5Object& object, const std::string& name, std::int64_t value) {
  recreate(object, name, H5::PredType::NATIVE_INT64, H5::DataSpace(H5S_SCALAR))
      .write(H5::PredType::NATIVE_INT64, &value);
}

void write_attribute(H5::H5Object& object, const std::string& name, const std::string& value) {
  H5::StrType type(H5::PredType::C_S1, H5T_VARIABLE);
  type.setCset(H5T_CSET_UTF8);
  recreate(object, name, type, H5::DataSpace(H5S_SCALAR)).write(type, value);
}

void write_attribute(H5::H5Object& object, const std::string& name,
                     const std::vector<double>& values) {
  const hsize_t n = values.size();
  recreate(object, name, H5::PredType::NATIVE_DOUBLE, H5::DataSpace(1, &n))
      .write(H5::PredType::NATIVE_DOUBLE, values.data());
}

double read_double_attribute(const H5::H5Object& object, const std::string& name,
                             const std::string& where) {
  const H5::Attribute attr = open_attribute(object, name, where);
  const auto cls = attr.getTypeClass();
  if ((cls != H5T_FLOAT && cls != H5T_INTEGER) || attr.getSpace().getSimpleExtentNpoints() != 1) {
    raise("{}: attribute '{}' must be a number", where, name);
  }
  double value = 0.0;
  attr.read(H5::PredType::NATIVE_DOUBLE, &value);
  return value;
}

std::int64_t read_integer_attribute(const H5::H5Object& object, const std::string& name,
                                    const std::string& where) {
  const H5::Attribute attr = open_attribute(object, name, where);
  if (attr.getTypeClass() != H5T_INTEGER || attr.getSpace().getSimpleExtentNpoints() != 1) {
    raise("{}: attribute '{}' must be an integer", where, name);
  }
  std::int64_t value = 0;
  attr.read(H5::PredType::NATIVE_INT64, &value);
  return value;
}

std::string read_string_attribute(const H5::H5Object& object, const std::string& name,
                                  const std::string& where) {
  const H5::Attribute attr = open_attribute(object, name, where);
  if (attr.getTypeClass() != H5T_STRING || attr.getSpace().getSimpleExtentNpoints() != 1) {
    raise("{}: attribute '{}' must be a string", where, name);
  }
  std::string value;
  attr.read(attr.getStrType(), value);
  // Fixed-length strings written by other tools may carry NUL padding.
  if (auto nul = value.find('\0'); nul != std::string::npos) value.resize(nul);
  return value;
}

std::vector<double> read_double_array_attribute(const H5::H5Object& object,
                                                const std::string& name,
                                                const std::string& where) {
  const H5::Attribute attr = open_attribute(object, name, where);
  const auto cls = attr.getTypeClass();
  if (cls != H5T_FLOAT && cls != H5T_INTEGER) {
    raise("{}: attribute '{}' must be numeric", where, name);
  }
  const auto n = attr.getSpace().getSimpleExtentNpoints();
  std::vector<double> values(static_cast<std::size_t>(n));
  if (n > 0) attr.read(H5::PredType::NATIVE_DOUBLE, values.data());
  return values;
}

partial_file::partial_file(std::filesystem::path final_path, replace_mode mode) : path_(std::move(final_path)), mode_(mode) {
  silence_library_errors();
  partial_path_ = path_;
  partial_path_ += ".partial";
  registration_ = std::make_unique<partial_registration>(partial_path_);
  // A partial file left by a killed run is ours to replace (a directory of that name is not).
  // Then the file is created once by hand: HDF5 reports a failure to create as "H5Fcreate
  // failed", the system says why. It is removed again so that HDF5 creates it anew
  // (H5F_ACC_EXCL) rather than truncating it: ext4 flushes a file truncated to zero on close
  // (its "replace via truncate" heuristic), 12 ms for 64 MB of features.
  std::error_code ec;
  if (std::filesystem::is_directory(std::filesystem::symlink_status(partial_path_, ec))) {
    raise("cannot create '{}': it is a directory", partial_path_.string());
  }
  if (!std::filesystem::remove(partial_path_, ec) && ec && ec != std::errc::no_such_file_or_directory) {
    raise("cannot create '{}': {}", partial_path_.string(), ec.message());
  }
  const int fd = ::open(partial_path_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) raise("cannot create '{}': {}", partial_path_.string(), std::strerror(errno));
  ::close(fd);
  ::unlink(partial_path_.c_str());
  try {
    // The file-creation list is also the root group's creation list: no time stamp there.
    H5::FileCreatPropList props;
    H5Pset_obj_track_times(props.getId(), 0);
    file_ = H5::H5File(partial_path_.string(), H5F_ACC_EXCL, props);
  } catch (const H5::Exception& e) {
    raise("cannot create '{}': {}", partial_path_.string(), describe(e));
  }
}

partial_file::~partial_file() {
  if (committed_) return;
  try {
    file_.close();
  } catch (...) {
    // Nothing to report from a destructor; the partial file is removed below either way.
  }
  std::error_code ignored;
  std::filesystem::remove(partial_path_, ignored);
}

void partial_file::commit() {
  try {
    file_.flush(H5F_SCOPE_GLOBAL);
    file_.close();
  } catch (const H5::Exception& e) {
    raise("cannot write '{}': {}", path_.string(), describe(e));
  }
  rename_into_place(partial_path_, path_, mode_);
  committed_ = true;
}

std::vector<hsize_t> dims_of(const H5::DataSet& dataset) {
  const H5::DataSpace space = dataset.getSpace();
  std::vector<hsize_t> dims(static_cast<std::size_t>(space.getSimpleExtentNdims()));
  if (!dims.empty()) space.getSimpleExtentDims(dims.data());
  return dims;
}

H5::DSetCreatPropList untimed_dataset_properties() {
  H5::DSetCreatPropList props;
  H5Pset_obj_track_times(props.getId(), 0);
  // Every row csipos extends a dataset by is written at once: filling new chunks with the fill
  // value first only costs a memset of every chunk (a fifth of `csipos features`, measured).
  H5Pset_fill_time(props.getId(), H5D_FILL_TIME_NEVER);
  return props;
}

H5::Group create_untimed_group(H5::Group& parent, const std::string& name) {
  const hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE);
  H5Pset_obj_track_times(gcpl, 0);
  const hid_t id = H5Gcreate2(parent.getId(), name.c_str(), H5P_DEFAULT, gcpl, H5P_DEFAULT);
  H5Pclose(gcpl);
  if (id < 0) throw H5::GroupIException("create_untimed_group", "cannot create group " + name);
  H5::Group group(id);
  H5Gclose(id);  // H5::Group took its own reference
  return group;
}

void write_2d(H5::Group& parent, const char* name, const H5::PredType& file_type, const H5::PredType& memory_type,
              const void* data, hsize_t rows, hsize_t cols) {
  const hsize_t dims[2] = {rows, cols};
  parent.createDataSet(name, file_type, H5::DataSpace(cols == 0 ? 1 : 2, dims), untimed_dataset_properties()).write(data, memory_type);
}

H5::DSetAccPropList uncached_access() {
  H5::DSetAccPropList access;
  access.setChunkCache(0, 0, 1.0);
  return access;
}

H5::DSetAccPropList uncached_access_if_unfiltered(const H5::Group& parent, const std::string& name) {
  const H5::DataSet probe = parent.openDataSet(name);
  const H5::DSetCreatPropList create = probe.getCreatePlist();
  return create.getNfilters() == 0 ? uncached_access() : H5::DSetAccPropList();
}

H5::DataSet create_extendible(H5::Group& parent, const std::string& name,
                              const H5::DataType& type, const std::vector<hsize_t>& row_dims,
                              hsize_t chunk_rows, const H5::DSetAccPropList& access) {
  std::vector<hsize_t> dims{0}, max_dims{H5S_UNLIMITED}, chunk{std::max<hsize_t>(chunk_rows, 1)};
  for (auto d : row_dims) {
    dims.push_back(d);
    max_dims.push_back(d);
    chunk.push_back(d);
  }
  H5::DSetCreatPropList props = untimed_dataset_properties();
  props.setChunk(static_cast<int>(chunk.size()), chunk.data());
  const H5::DataSpace space(static_cast<int>(dims.size()), dims.data(), max_dims.data());
  return parent.createDataSet(name, type, space, props, access);
}

void append_rows(H5::DataSet& dataset, const H5::DataType& memory_type, const void* data,
                 hsize_t rows) {
  silence_library_errors();
  if (rows == 0) return;
  std::vector<hsize_t> dims = dims_of(dataset);
  const hsize_t first = dims[0];
  dims[0] += rows;
  dataset.extend(dims.data());
  std::vector<hsize_t> offset(dims.size(), 0), count = dims;
  offset[0] = first;
  count[0] = rows;
  H5::DataSpace file_space = dataset.getSpace();
  file_space.selectHyperslab(H5S_SELECT_SET, count.data(), offset.data());
  const H5::DataSpace memory_space(static_cast<int>(count.size()), count.data());
  dataset.write(data, memory_type, memory_space, file_space);
}

void read_rows(const H5::DataSet& dataset, const H5::DataType& memory_type, void* out,
               hsize_t first, hsize_t rows) {
  silence_library_errors();
  if (rows == 0) return;
  const std::vector<hsize_t> dims = dims_of(dataset);
  std::vector<hsize_t> offset(dims.size(), 0), count = dims;
  offset[0] = first;
  count[0] = rows;
  H5::DataSpace file_space = dataset.getSpace();
  file_space.selectHyperslab(H5S_SELECT_SET, count.data(), offset.data());
  const H5::DataSpace memory_space(static_cast<int>(count.size()), count.data());
  dataset.read(out, memory_type, memory_space, file_space);
}

}  // namespace csipos::io::hdf5
