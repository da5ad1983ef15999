// SPDX-License-Identifier: MIT
// A small row-major multi-dimensional view (std::mdspan arrives with C++23 and g++ 12 lacks it).
// Shapes are named in the comments of whoever hands one out, e.g. csi as
// [num_samples, num_subcarriers, num_rx, num_tx].
#pragma once

#include "csipos/core/check.h"

#include <array>
#include <cstddef>
#include <span>

namespace csipos {

/// Row-major extents of rank R.
template <std::size_t Rank>
struct extents {
  std::array<std::size_t, Rank> dims{};

  /// Total number of elements.
  constexpr std::size_t size() const {
    std::size_t n = 1;
    for (auto d : dims) n *= d;
    return n;
  }
  constexpr std::size_t operator[](std::size_t axis) const { return dims[axis]; }

  /// Flat row-major offset of a multi-index; checks bounds.
  template <typename... Index>
  constexpr std::size_t offset(Index... index) const {
    static_assert(sizeof...(Index) == Rank, "one index per dimension");
    const std::array<std::size_t, Rank> idx{static_cast<std::size_t>(index)...};
    std::size_t flat = 0;
    for (std::size_t axis = 0; axis < Rank; ++axis) {
      CSIPOS_CHECK(idx[axis] < dims[axis], "index {} out of range {} on axis {}", idx[axis],
                   dims[axis], axis);
      flat = flat * dims[axis] + idx[axis];
    }
    return flat;
  }
};

template <typename... D>
extents(D...) -> extents<sizeof...(D)>;

/// Non-owning row-major view of rank R over contiguous data.
template <typename T, std::size_t Rank>
class md_span {
 public:
  constexpr md_span() = default;
  constexpr md_span(std::span<T> data, extents<Rank> shape) : data_(data), shape_(shape) {
    CSIPOS_CHECK_EQ(data.size(), shape.size());
  }

  constexpr const extents<Rank>& shape() const { return shape_; }
  constexpr std::size_t extent(std::size_t axis) const { return shape_.dims[axis]; }
  constexpr std::span<T> flat() const { return data_; }
  constexpr T* data() const { return data_.data(); }

  template <typename... Index>
  constexpr T& operator()(Index... index) const {
    return data_[shape_.offset(index...)];
  }

  /// The contiguous sub-block at leading index i (rank R-1 view), e.g. one sample of a batch.
  constexpr md_span<T, Rank - 1> operator[](std::size_t i) const
    requires(Rank > 1)
  {
    extents<Rank - 1> inner;
    for (std::size_t axis = 1; axis < Rank; ++axis) inner.dims[axis - 1] = shape_.dims[axis];
    CSIPOS_CHECK(i < shape_.dims[0], "index {} out of range {}", i, shape_.dims[0]);
    return md_span<T, Rank - 1>(data_.subspan(i * inner.size(), inner.size()), inner);
  }

 private:
  std::span<T> data_{};
  extents<Rank> shape_{};
};

}  // namespace csipos
