// SPDX-License-Identifier: MIT
#include "csipos/dsp/gemm.h"

#include "csipos/core/check.h"

#include <cblas.h>
#include <omp.h>

namespace csipos::dsp {

void gemm_cf32(std::size_t m, std::size_t n, std::size_t k, std::span<const cf32> a,
               std::span<const cf32> b, bool b_transposed, std::span<cf32> c) {
  CSIPOS_CHECK_EQ(a.size(), m * k);
  CSIPOS_CHECK_EQ(b.size(), k * n);
  CSIPOS_CHECK_EQ(c.size(), m * n);
  if (m == 0 || n == 0) return;
  const cf32 one(1.0f), zero(0.0f);
  cblas_cgemm(CblasRowMajor, CblasNoTrans, b_transposed ? CblasTrans : CblasNoTrans,
              static_cast<blasint>(m), static_cast<blasint>(n), static_cast<blasint>(k), &one,
              a.data(), static_cast<blasint>(k), b.data(),
              static_cast<blasint>(b_transposed ? k : n), &zero, c.data(), static_cast<blasint>(n));
}

void gemm_f32_bt(std::size_t m, std::size_t n, std::size_t k, std::span<const float> a,
                 std::span<const float> b, std::span<float> c) {
  CSIPOS_CHECK_EQ(a.size(), m * k);
  CSIPOS_CHECK_EQ(b.size(), n * k);
  CSIPOS_CHECK_EQ(c.size(), m * n);
  if (m == 0 || n == 0) return;
  if (m == 1) {  // one row: a matrix-vector product, c = B a
    cblas_sgemv(CblasRowMajor, CblasNoTrans, static_cast<blasint>(n), static_cast<blasint>(k), 1.0f,
                b.data(), static_cast<blasint>(k), a.data(), 1, 0.0f, c.data(), 1);
    return;
  }
  cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, static_cast<blasint>(m), static_cast<blasint>(n),
              static_cast<blasint>(k), 1.0f, a.data(), static_cast<blasint>(k), b.data(),
              static_cast<blasint>(k), 0.0f, c.data(), static_cast<blasint>(n));
}

// OpenBLAS (OpenMP build) sizes each call by the calling thread's OpenMP setting, which
// omp_set_num_threads changes for that thread alone. openblas_set_num_threads would also
// rewrite process-wide state (its thread count and, unlocked, its shared buffers), which many
// threads entering scopes at once must not do. Inside an OpenMP region BLAS runs on one thread
// anyway, so the scope leaves the setting alone there.
blas_thread_scope::blas_thread_scope(int num_threads) : previous_(omp_get_max_threads()), active_(!omp_in_parallel()) {
  if (active_) omp_set_num_threads(num_threads);
}

blas_thread_scope::~blas_thread_scope() {
  if (active_) omp_set_num_threads(previous_);
}

}  // namespace csipos::dsp
