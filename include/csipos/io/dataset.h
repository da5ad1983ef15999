// SPDX-License-Identifier: MIT
// The csipos dataset file (docs/dataset-format.md): one HDF5 file per
// campaign holding ground-truth positions and, per AP, complex CSI [N, W, MR, MT]. Readable by
// h5py and MATLAB without csipos; complex values use h5py's {r, i} compound of float32.
//
// Both sides stream: the writer appends chunks of rows, the reader reads any row range, so files
// larger than memory are fine.
#pragma once

#include "csipos/io/fingerprint.h"

#include "csipos/core/complex.h"
#include "csipos/core/ofdm_numerology.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace csipos::io {

/// Version of the layout written by this build; readers reject others.
inline constexpr int dataset_format_version = 1;

/// One access point of a dataset (group /ap/<b>).
struct ap_info {
  /// Human-readable name, e.g. "AP1".
  std::string name;
  /// Receive antennas MR at the AP, >= 1.
  int num_rx = 4;
  /// Transmit antennas MT at the UE, >= 1.
  int num_tx = 2;
  /// AP array centre [m] in the dataset's frame, if known.
  std::optional<std::array<double, 3>> position_m;

  friend bool operator==(const ap_info&, const ap_info&) = default;
};

/// Everything about a dataset except its rows.
struct dataset_header {
  /// Carrier, bandwidth, W, spacing, C and the trained tones.
  ofdm_numerology numerology;
  /// Spatial dimensions D of the positions: 2 or 3.
  int num_dims = 2;
  /// The APs, in the order of /ap/0, /ap/1, ...
  std::vector<ap_info> aps;
  /// Scenario name (optional attribute; empty when absent).
  std::string scenario;
  /// Program that wrote the file.
  std::string created_by;
  /// Whether /time_s is present.
  bool has_time = false;
  /// Whether /ap/<b>/valid is present (for every AP, or none).
  bool has_valid = false;
  /// Optional target area [m] (attributes area_min_m / area_max_m, D values each): the region
  /// positioning is meant for, e.g. the scenario's robot area. Grids default to it.
  std::vector<double> area_min_m, area_max_m;

  friend bool operator==(const dataset_header&, const dataset_header&) = default;
};

/// Checks a header before writing it (AP names distinct among those given); throws
/// csipos::error naming the field.
void validate(const dataset_header& header);

/// The room rule of every check that two files (or a model and a file) are of one room: their
/// scenario names differ, or their target areas, only where both record one.
bool other_scenario(const std::string& a, const std::string& b);
bool other_area(const std::vector<double>& min_a_m, const std::vector<double>& max_a_m, const std::vector<double>& min_b_m,
                const std::vector<double>& max_b_m);

/// The name AP b goes by: its own, or "AP<b+1>" when it has none (what the file stores).
std::string ap_name(const dataset_header& header, std::size_t b);

/// Whether `ap` is an index (decimal digits only): AP names never are (validate refuses them).
bool is_ap_index_text(const std::string& ap);

/// The dataset index of the AP `ap` names (a receiver_id's, core/receiver_id.h): digits are the
/// index 0..B-1 - the form `--ap 1` and checkpoints written before models named their AP use -
/// anything else the AP of that name. The one place an AP's name becomes its position in a
/// dataset's layout. Throws csipos::error naming `file` and its APs.
std::size_t ap_index(const dataset_header& header, const std::string& ap, const std::string& file);

/// A block of consecutive rows.
struct dataset_chunk {
  /// Number of rows n in this chunk.
  std::size_t num_samples = 0;
  /// Ground truth [n, D], metres.
  std::vector<double> positions;
  /// Timestamps [n], seconds; empty when the dataset has none.
  std::vector<double> time_s;
  /// Per AP b: CSI [n, W, MR_b, MT_b], centred subcarrier order; untrained tones are 0.
  std::vector<std::vector<cf32>> csi;
  /// Per AP b: [n] 1 where the AP heard the packet; empty when the dataset has none.
  std::vector<std::vector<std::uint8_t>> valid;
};

/// Allocates a chunk of n rows shaped for `header`, zero-filled.
dataset_chunk make_chunk(const dataset_header& header, std::size_t num_samples);

/// Writes a dataset file. Rows go to `<path>.partial` and the file appears under its real name
/// only when commit() succeeds, so a crash or an error never leaves a half-written dataset (and
/// never clobbers an existing good file before the new one is complete).
class dataset_writer {
 public:
  /// Creates `<path>.partial`; throws csipos::error when the header is invalid or the file
  /// cannot be created. `chunk_rows` sets the HDF5 chunk height (0: about 1 MiB per AP chunk).
  dataset_writer(std::filesystem::path path, const dataset_header& header,
                 std::size_t chunk_rows = 0);
  /// Discards the partial file unless commit() succeeded.
  ~dataset_writer();
  dataset_writer(const dataset_writer&) = delete;
  dataset_writer& operator=(const dataset_writer&) = delete;

  /// Appends rows. Checks shapes and finiteness (throws csipos::error); forces untrained tones
  /// to 0, as the format requires.
  void append(const dataset_chunk& chunk);
  /// Rows written so far.
  std::size_t num_samples() const;
  /// Flushes, closes and renames the file into place.
  void commit();

 private:
  struct impl;
  std::unique_ptr<impl> impl_;
};

/// Reads and validates a dataset file. Construction checks every attribute and shape; read()
/// checks the values it returns (finite CSI and positions).
class dataset_reader {
 public:
  /// Opens and validates; throws csipos::error "cannot read '<path>': <what is wrong>".
  explicit dataset_reader(std::filesystem::path path);
  ~dataset_reader();
  dataset_reader(dataset_reader&&) noexcept;
  dataset_reader& operator=(dataset_reader&&) noexcept;

  const dataset_header& header() const;
  /// Rows N.
  std::size_t num_samples() const;
  const std::filesystem::path& path() const;

  /// Rows [first, first + count); count is clipped to the end of the file.
  dataset_chunk read(std::size_t first, std::size_t count) const;
  /// The same rows into `out`, reusing its buffers: a streaming loop that reads every chunk into
  /// one dataset_chunk touches its memory once, not once per chunk.
  void read_into(std::size_t first, std::size_t count, dataset_chunk& out) const;
  /// The same, for a reader shared by threads: every HDF5 call is made under `hdf5_calls` (the
  /// lock that serialises the caller's other HDF5 calls), and CSI that HDF5 stores as raw rows
  /// (csipos's files and h5py's defaults, up to 4,096 chunks: io/raw_rows_impl.h) is copied from
  /// the file outside it, beside what the other threads do. Concurrent calls on one reader are
  /// safe.
  void read_into(std::size_t first, std::size_t count, dataset_chunk& out, std::mutex& hdf5_calls) const;
  /// All positions [N, D] (small even for large files).
  std::vector<double> read_positions() const;
  /// All timestamps [N]; empty when the dataset has none.
  std::vector<double> read_times() const;
  /// AP b's valid flags [N]; empty when the dataset has none.
  std::vector<std::uint8_t> read_valid(std::size_t ap) const;

 private:
  struct impl;
  std::unique_ptr<impl> impl_;
};



}  // namespace csipos::io
