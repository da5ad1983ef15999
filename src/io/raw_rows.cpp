// SPDX-License-Identifier: MIT
#include "raw_rows_impl.h"

#include "csipos/core/check.h"

#include <H5FDsec2.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace csipos::io::hdf5 {

int raw_descriptor(const H5::H5File& file) {
  const hid_t access = H5Fget_access_plist(file.getId());
  if (access < 0) return -1;
  void* handle = nullptr;
  const bool sec2 = H5Pget_driver(access) == H5FD_SEC2 && H5Fget_vfd_handle(file.getId(), access, &handle) >= 0 &&
                    handle != nullptr;
  H5Pclose(access);
  if (!sec2) return -1;
  const hid_t creation = H5Fget_create_plist(file.getId());
  if (creation < 0) return -1;
  hsize_t user_block = 1;
  const bool plain = H5Pget_userblock(creation, &user_block) >= 0 && user_block == 0;
  H5Pclose(creation);
  return plain ? *static_cast<const int*>(handle) : -1;
}

std::optional<raw_rows> raw_rows::probe(const H5::DataSet& dataset, const H5::DataType& memory_type) {
  silence_library_errors();
  try {
    if (!(dataset.getDataType() == memory_type)) return std::nullopt;
    const H5::DSetCreatPropList creation = dataset.getCreatePlist();
    if (creation.getNfilters() != 0 || creation.getExternalCount() != 0) return std::nullopt;
    const std::vector<hsize_t> dims = dims_of(dataset);
    if (dims.empty()) return std::nullopt;
    raw_rows r;
    r.dataset_ = dataset.getId();
    r.rank_ = dims.size();
    r.row_bytes_ = memory_type.getSize();
    for (std::size_t d = 1; d < dims.size(); ++d) r.row_bytes_ *= dims[d];
    switch (creation.getLayout()) {
      case H5D_CONTIGUOUS: {
        const haddr_t offset = H5Dget_offset(r.dataset_);
        if (offset == HADDR_UNDEF) return std::nullopt;  // not yet allocated: HDF5 reads fill values
        r.contiguous_offset_ = offset;
        return r;
      }
      case H5D_CHUNKED: {
        std::vector<hsize_t> chunk(dims.size());
        if (creation.getChunk(static_cast<int>(chunk.size()), chunk.data()) != static_cast<int>(chunk.size())) {
          return std::nullopt;
        }
        // Only chunks of whole rows hold runs of rows.
        for (std::size_t d = 1; d < dims.size(); ++d) {
          if (chunk[d] != dims[d]) return std::nullopt;
        }
        r.chunk_rows_ = chunk[0];
        if (r.chunk_rows_ == 0 || (dims[0] + r.chunk_rows_ - 1) / r.chunk_rows_ > max_chunks) return std::nullopt;
        return r;
      }
      default:
        return std::nullopt;  // compact or virtual
    }
  } catch (const H5::Exception&) {
    return std::nullopt;  // HDF5's own read reports whatever is wrong
  }
}

bool raw_rows::ranges(std::size_t first, std::size_t count, std::vector<file_range>& out) const {
  out.clear();
  if (count == 0) return true;
  if (chunk_rows_ == 0) {
    out.push_back({contiguous_offset_ + first * row_bytes_, count * row_bytes_});
    return true;
  }
  std::vector<hsize_t> origin(rank_, 0);
  for (std::size_t row = first; row < first + count;) {
    const std::size_t chunk_first = row / chunk_rows_ * chunk_rows_;
    const std::size_t take = std::min(first + count, chunk_first + chunk_rows_) - row;
    origin[0] = chunk_first;
    unsigned filters = 0;
    haddr_t address = HADDR_UNDEF;
    hsize_t size = 0;
    if (H5Dget_chunk_info_by_coord(dataset_, origin.data(), &filters, &address, &size) < 0 || address == HADDR_UNDEF ||
        size != chunk_rows_ * row_bytes_) {
      return false;
    }
    out.push_back({address + (row - chunk_first) * row_bytes_, take * row_bytes_});
    row += take;
  }
  return true;
}

std::optional<std::string> read_ranges(int fd, std::span<const file_range> ranges, std::span<std::byte> out) {
  std::size_t at = 0;
  for (const auto& r : ranges) {
    CSIPOS_CHECK(at + r.bytes <= out.size(), "{} bytes of ranges into {}", at + r.bytes, out.size());
    for (std::size_t done = 0; done < r.bytes;) {
      const ssize_t got = ::pread(fd, out.data() + at + done, r.bytes - done, static_cast<off_t>(r.offset + done));
      if (got < 0 && errno == EINTR) continue;
      if (got < 0) return std::strerror(errno);
      if (got == 0) return fmt::format("the file ends before byte {}, where its data lies (a truncated file)", r.offset + done + 1);
      done += static_cast<std::size_t>(got);
    }
    at += r.bytes;
  }
  CSIPOS_CHECK_EQ(at, out.size());
  return std::nullopt;
}

}  // namespace csipos::io::hdf5
