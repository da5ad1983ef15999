// SPDX-License-Identifier: MIT
// The one DFT interface of csipos. Every FFT in the library goes through it, so tests can swap in
// the O(N^2) reference and benchmarks can swap backends.
#pragma once

#include "csipos/core/complex.h"

#include <cstddef>
#include <memory>
#include <span>

namespace csipos::dsp {

/// forward: X[k] = sum_n x[n] exp(-j 2 pi n k / N);
/// inverse: x[n] = sum_k X[k] exp(+j 2 pi n k / N), unnormalised (no 1/N).
enum class dft_direction { forward, inverse };

/// A batched, multi-dimensional complex DFT over row-major data.
class dft {
 public:
  virtual ~dft() = default;

  /// Transforms a batch of row-major arrays of shape `dims` (1-D: {N}, 2-D: {rows, cols}).
  /// `in.size()` must be a multiple of prod(dims); that multiple is the batch size. `in` and `out`
  /// have equal size and may be the same span (in place). Safe to call from several threads.
  virtual void transform(std::span<const cf32> in, std::span<cf32> out,
                         std::span<const std::size_t> dims, dft_direction direction) const = 0;

  /// 1-D convenience: a batch of length-`size` vectors.
  void transform_1d(std::span<const cf32> in, std::span<cf32> out, std::size_t size,
                    dft_direction direction) const {
    const std::size_t dims[1] = {size};
    transform(in, out, dims, direction);
  }
};

/// FFTW backend (single precision). Plans are made once per (dims, batch, direction, in-place)
/// and reused; planning is serialised because FFTW's planner is not thread-safe, execution is not.
std::unique_ptr<dft> make_dft_fftw();

/// O(N^2) per axis reference, accumulated in double precision. For tests.
std::unique_ptr<dft> make_dft_reference();

}  // namespace csipos::dsp
