// SPDX-License-Identifier: MIT
#include "csipos/dsp/gemm.h"

#include "csipos/core/check.h"
#include "csipos/core/error.h"

#include <cblas.h>
#include <dlfcn.h>
#include <omp.h>

#include <string>

namespace csipos::dsp {
namespace {

// OpenBLAS, opened by the first product: linking it would make every process load it (2.3 ms
// of each start on 2 cores, with libgfortran and libquadmath), and most commands never call it.
// The OpenMP build the headers come from (its path found at configure time), else whichever the
// soname names; either way it must be an OpenMP build, for blas_thread_scope below.
struct openblas {
  decltype(&cblas_cgemm) cgemm;
  decltype(&cblas_sgemm) sgemm;
  decltype(&cblas_sgemv) sgemv;
};

std::string loader_error() {
  const char* why = ::dlerror();
  return why != nullptr ? why : "unknown reason";
}

const openblas& blas() {
  static const openblas functions = [] {
    void* library = ::dlopen(CSIPOS_OPENBLAS_PATH, RTLD_NOW | RTLD_LOCAL);
    const char* opened = CSIPOS_OPENBLAS_PATH;
    if (library == nullptr) {
      library = ::dlopen(CSIPOS_OPENBLAS_SONAME, RTLD_NOW | RTLD_LOCAL);
      opened = CSIPOS_OPENBLAS_SONAME;
    }
    if (library == nullptr) {
      raise("cannot load OpenBLAS ('{}'; Debian: apt-get install libopenblas0-openmp): {}", CSIPOS_OPENBLAS_SONAME,
            loader_error());
    }
    auto symbol = [&](const char* name) {
      void* f = ::dlsym(library, name);
      if (f == nullptr) {
        const std::string why = loader_error();
        ::dlclose(library);
        raise("OpenBLAS ('{}') has no {}: {}", opened, name, why);
      }
      return f;
    };
    const auto parallel = reinterpret_cast<int (*)()>(symbol("openblas_get_parallel"));
    if (parallel() != 2) {  // 0 serial, 1 pthreads, 2 OpenMP
      ::dlclose(library);
      raise("OpenBLAS '{}' is not the OpenMP build (Debian: apt-get install libopenblas0-openmp)", opened);
    }
    return openblas{reinterpret_cast<decltype(&cblas_cgemm)>(symbol("cblas_cgemm")),
                    reinterpret_cast<decltype(&cblas_sgemm)>(symbol("cblas_sgemm")),
                    reinterpret_cast<decltype(&cblas_sgemv)>(symbol("cblas_sgemv"))};
  }();
  return functions;
}

}  // namespace

void gemm_cf32(std::size_t m, std::size_t n, std::size_t k, std::span<const cf32> a,
               std::span<const cf32> b, bool b_transposed, std::span<cf32> c) {
  CSIPOS_CHECK_EQ(a.size(), m * k);
  CSIPOS_CHECK_EQ(b.size(), k * n);
  CSIPOS_CHECK_EQ(c.size(), m * n);
  if (m == 0 || n == 0) return;
  const cf32 one(1.0f), zero(0.0f);
  blas().cgemm(CblasRowMajor, CblasNoTrans, b_transposed ? CblasTrans : CblasNoTrans,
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
    blas().sgemv(CblasRowMajor, CblasNoTrans, static_cast<blasint>(n), static_cast<blasint>(k), 1.0f,
                b.data(), static_cast<blasint>(k), a.data(), 1, 0.0f, c.data(), 1);
    return;
  }
  blas().sgemm(CblasRowMajor, CblasNoTrans, CblasTrans, static_cast<blasint>(m), static_cast<blasint>(n),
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
