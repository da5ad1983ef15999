// SPDX-License-Identifier: MIT
// HDF5 helpers shared by the dataset file and the other HDF5 files csipos writes (features,
// predictions). Private to src/: H5Cpp.h never reaches a public header.
#pragma once

#include "csipos/core/complex.h"
#include "csipos/core/partial_files.h"

#include <H5Cpp.h>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace csipos::io::hdf5 {

/// Silences HDF5's own stderr error printing; csipos reports errors itself. Idempotent.
void silence_library_errors();

/// The innermost message of HDF5's current error stack (e.g. "truncated file: eof = ..."), or
/// the exception's own text when the stack is empty.
std::string describe(const H5::Exception& e);

/// Checks a file before HDF5 opens it; throws csipos::error "<where>: no such file" / "is a
/// directory, not a file" / the system's reason it cannot be read / "not an HDF5 file".
void check_input_file(const std::filesystem::path& path, const std::string& where);

/// h5py's complex64 convention: compound {r: float32, i: float32}.
const H5::CompType& complex64_type();
/// True when `type` is a compound of exactly two floating-point members named r and i.
bool is_complex_compound(const H5::DataType& type);

// Attributes. Writers overwrite; readers throw csipos::error("<where> ...") when the attribute is
// missing or has the wrong class.
void write_attribute(H5::H5Object& object, const std::string& name, double value);
void write_attribute(H5::H5Object& object, const std::string& name, std::int64_t value);
void write_attribute(H5::H5Object& object, const std::string& name, const std::string& value);
void write_attribute(H5::H5Object& object, const std::string& name,
                     const std::vector<double>& values);

double read_double_attribute(const H5::H5Object& object, const std::string& name,
                             const std::string& where);
std::int64_t read_integer_attribute(const H5::H5Object& object, const std::string& name,
                                    const std::string& where);
std::string read_string_attribute(const H5::H5Object& object, const std::string& name,
                                  const std::string& where);
std::vector<double> read_double_array_attribute(const H5::H5Object& object,
                                                const std::string& name,
                                                const std::string& where);

/// An HDF5 file written as `<path>.partial` (without object time stamps) that appears under its
/// real name only on commit(); destroyed uncommitted, it closes and removes the partial file.
/// All csipos writers go through it, so no reader ever sees a half-written file.
class partial_file {
 public:
  /// Creates the partial file; throws csipos::error "cannot create '<path>.partial': ...".
  /// `mode`: how commit() replaces an existing file (core/partial_files.h); data files a rerun
  /// reproduces skip ext4's flush, checkpoints keep it.
  explicit partial_file(std::filesystem::path final_path, replace_mode mode = replace_mode::unflushed);
  ~partial_file();
  partial_file(const partial_file&) = delete;
  partial_file& operator=(const partial_file&) = delete;

  H5::H5File& file() { return file_; }
  const std::filesystem::path& path() const { return path_; }
  bool committed() const { return committed_; }
  /// Closes and renames into place; throws csipos::error "cannot write '<path>': ...".
  void commit();

 private:
  std::filesystem::path path_, partial_path_;
  replace_mode mode_;
  std::unique_ptr<partial_registration> registration_;  // removed on SIGINT/SIGTERM too
  H5::H5File file_;
  bool committed_ = false;
};

/// Dimensions of a dataset's dataspace.
std::vector<hsize_t> dims_of(const H5::DataSet& dataset);

/// Creation properties without modification times, so equal content gives equal bytes
/// (HDF5 stamps every object header with the time by default).
H5::DSetCreatPropList untimed_dataset_properties();
/// Writes `data` as a new untimed dataset [rows, cols] (a 1-D [rows] one when cols is 0).
void write_2d(H5::Group& parent, const char* name, const H5::PredType& file_type, const H5::PredType& memory_type,
              const void* data, hsize_t rows, hsize_t cols);
/// Creates a group without a modification time.
H5::Group create_untimed_group(H5::Group& parent, const std::string& name);

/// Access without HDF5's chunk cache, for the large datasets read or written hundreds of rows at
/// a time (the CSI, the features): rows then move between the page cache and the caller's buffer
/// in one copy, instead of through the cache's own chunk buffer. Only for unfiltered chunks:
/// a compressed chunk would be decompressed again by every read that touches it.
H5::DSetAccPropList uncached_access();
/// uncached_access() for `dataset` when its chunks are unfiltered, else the default access.
H5::DSetAccPropList uncached_access_if_unfiltered(const H5::Group& parent, const std::string& name);

/// Creates a chunked dataset whose first dimension starts at 0 rows and is unlimited.
H5::DataSet create_extendible(H5::Group& parent, const std::string& name,
                              const H5::DataType& type, const std::vector<hsize_t>& row_dims,
                              hsize_t chunk_rows, const H5::DSetAccPropList& access = H5::DSetAccPropList::DEFAULT);
/// Grows `dataset` along its first dimension by `rows` and writes `data` ([rows, row_dims...])
/// into the new rows.
void append_rows(H5::DataSet& dataset, const H5::DataType& memory_type, const void* data,
                 hsize_t rows);
/// Reads rows [first, first + rows) of `dataset` into `out` ([rows, row_dims...]).
void read_rows(const H5::DataSet& dataset, const H5::DataType& memory_type, void* out,
               hsize_t first, hsize_t rows);

}  // namespace csipos::io::hdf5
