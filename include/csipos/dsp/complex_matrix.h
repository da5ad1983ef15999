// SPDX-License-Identifier: MIT
// A plain dense complex matrix and the linear algebra the pipeline needs (the left pseudo-inverse
// of docs/features.md, "Delay-domain transform"). Eigen does the work inside src/; it does not leak into headers.
#pragma once

#include "csipos/core/check.h"
#include "csipos/core/complex.h"

#include <cstddef>
#include <vector>

namespace csipos::dsp {

/// Row-major dense complex matrix [rows, cols].
struct complex_matrix {
  std::size_t rows = 0;
  std::size_t cols = 0;
  std::vector<cf64> data;

  complex_matrix() = default;
  complex_matrix(std::size_t num_rows, std::size_t num_cols)
      : rows(num_rows), cols(num_cols), data(num_rows * num_cols) {}

  cf64& operator()(std::size_t r, std::size_t c) {
    CSIPOS_CHECK(r < rows && c < cols, "({}, {}) outside {}x{}", r, c, rows, cols);
    return data[r * cols + c];
  }
  const cf64& operator()(std::size_t r, std::size_t c) const {
    CSIPOS_CHECK(r < rows && c < cols, "({}, {}) outside {}x{}", r, c, rows, cols);
    return data[r * cols + c];
  }
};

/// Product a * b.
complex_matrix multiply(const complex_matrix& a, const complex_matrix& b);

/// Conjugate transpose.
complex_matrix adjoint(const complex_matrix& a);

/// Moore-Penrose pseudo-inverse via SVD; singular values below `relative_tolerance` times the
/// largest are treated as zero. For a full-column-rank tall matrix this is the left inverse
/// (A^H A)^-1 A^H, so pinv(A) * A = I.
complex_matrix pseudo_inverse(const complex_matrix& a, double relative_tolerance = 1e-12);

}  // namespace csipos::dsp
