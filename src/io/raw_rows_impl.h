// SPDX-License-Identifier: MIT
// The rows of an HDF5 dataset as byte ranges of its file, for datasets that store them as raw
// bytes. The bulk of a dataset - its CSI - is then read with pread outside HDF5's calls, whose
// lock serialises every thread: in `csipos features` one worker's copy then runs beside another
// worker's HDF5 calls (pipeline::stream_features, docs/features.md). Private to src/io.
#pragma once

#include "hdf5_support_impl.h"

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace csipos::io::hdf5 {

/// Bytes [offset, offset + bytes) of a file.
struct file_range {
  std::uint64_t offset = 0;
  std::size_t bytes = 0;
};

/// The descriptor of `file` when HDF5 has it open on its default (sec2) driver without a user
/// block, so that HDF5's addresses are offsets in it; -1 otherwise. It stays HDF5's: valid while
/// `file` is open, never closed by the caller.
int raw_descriptor(const H5::H5File& file);

/// Where the rows [N, ...] of one dataset lie in its file, for a dataset stored as raw rows: no
/// filters and no external storage, the file type equal to `memory_type` (the same members,
/// offsets, sizes and byte order, so the bytes need no conversion), and laid out contiguously or
/// in at most max_chunks chunks of whole rows.
class raw_rows {
 public:
  /// HDF5 1.10 finds a chunk's address by walking its chunk index from the start
  /// (H5Dget_chunk_info_by_coord, 19 ns a chunk here): at 4,096 chunks a lookup costs at most
  /// 80 us, beside the 100-250 us of copying a 1 MiB chunk. A dataset of more chunks is read by
  /// HDF5, whose own lookups do not walk the index.
  static constexpr std::size_t max_chunks = 4096;

  /// nullopt when the dataset is not stored as raw rows.
  static std::optional<raw_rows> probe(const H5::DataSet& dataset, const H5::DataType& memory_type);

  /// Bytes per row.
  std::size_t row_bytes() const { return row_bytes_; }

  /// The file ranges of rows [first, first + count), in row order: one per chunk they touch, or
  /// one in all for a contiguous dataset. False when a chunk is not allocated (a never-written
  /// chunk reads as fill values: read it through HDF5). HDF5 calls: serialise them with the
  /// file's others.
  bool ranges(std::size_t first, std::size_t count, std::vector<file_range>& out) const;

 private:
  raw_rows() = default;

  hid_t dataset_ = H5I_INVALID_HID;  // the caller's own handle, which outlives this
  std::size_t rank_ = 0;
  std::size_t row_bytes_ = 0;
  std::size_t chunk_rows_ = 0;           // 0: contiguous
  std::uint64_t contiguous_offset_ = 0;  // where row 0 lies, contiguous only
};

/// Reads the ranges, one after another, into `out` (their total size). nullopt when every byte
/// was read, else why not: the system's reason, or "the file ends before byte <n>, ..." for a
/// file truncated since it was opened (the caller names the file and the rows, and only then).
std::optional<std::string> read_ranges(int fd, std::span<const file_range> ranges, std::span<std::byte> out);

}  // namespace csipos::io::hdf5
