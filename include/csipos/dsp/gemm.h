// SPDX-License-Identifier: MIT
// Dense single-precision (complex and real) matrix products through OpenBLAS (runtime-dispatched AVX2/AVX-512
// kernels). The one place csipos calls BLAS; cblas.h stays in src/.
#pragma once

#include "csipos/core/complex.h"

#include <cstddef>
#include <span>

namespace csipos::dsp {

/// c [m, n] = a [m, k] * b [k, n]^T when `b_transposed` (b stored as [n, k]), else a * b with b
/// stored [k, n]. All row-major, contiguous.
void gemm_cf32(std::size_t m, std::size_t n, std::size_t k, std::span<const cf32> a,
               std::span<const cf32> b, bool b_transposed, std::span<cf32> c);

/// c [m, n] = a [m, k] * b [n, k]^T (b stored as [n, k], the layout of a linear layer's
/// weights [out, in]). All row-major, contiguous.
void gemm_f32_bt(std::size_t m, std::size_t n, std::size_t k, std::span<const float> a,
                 std::span<const float> b, std::span<float> c);

/// The BLAS thread count of the calling thread while the scope lives, then the previous one.
/// With the OpenMP build of OpenBLAS the count is the calling thread's OpenMP setting, so one
/// thread's scope does not change another's. The thread policy (docs/architecture.md): csipos
/// never sets BLAS threads outside such a scope - the feature extractor's workers run BLAS on one
/// thread each (they already share the cores), a batch network product uses the threads its
/// caller gives it.
class blas_thread_scope {
 public:
  explicit blas_thread_scope(int num_threads);
  ~blas_thread_scope();
  blas_thread_scope(const blas_thread_scope&) = delete;
  blas_thread_scope& operator=(const blas_thread_scope&) = delete;

 private:
  int previous_;
  bool active_;
};

}  // namespace csipos::dsp
