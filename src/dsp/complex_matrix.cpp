// SPDX-License-Identifier: MIT
#include "csipos/dsp/complex_matrix.h"

#include <Eigen/Dense>
#include <Eigen/SVD>

namespace csipos::dsp {
namespace {

using eigen_matrix = Eigen::Matrix<cf64, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

Eigen::Map<const eigen_matrix> view(const complex_matrix& m) {
  return {m.data.data(), static_cast<Eigen::Index>(m.rows), static_cast<Eigen::Index>(m.cols)};
}

complex_matrix from_eigen(const eigen_matrix& e) {
  complex_matrix m(static_cast<std::size_t>(e.rows()), static_cast<std::size_t>(e.cols()));
  Eigen::Map<eigen_matrix>(m.data.data(), e.rows(), e.cols()) = e;
  return m;
}

}  // namespace

complex_matrix multiply(const complex_matrix& a, const complex_matrix& b) {
  CSIPOS_CHECK(a.cols == b.rows, "{}x{} times {}x{}", a.rows, a.cols, b.rows, b.cols);
  return from_eigen(view(a) * view(b));
}

complex_matrix adjoint(const complex_matrix& a) { return from_eigen(view(a).adjoint()); }

complex_matrix pseudo_inverse(const complex_matrix& a, double relative_tolerance) {
  CSIPOS_CHECK(a.rows > 0 && a.cols > 0);
  Eigen::BDCSVD<Eigen::MatrixXcd> svd(view(a), Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd& sigma = svd.singularValues();
  const double cutoff = relative_tolerance * sigma(0);
  Eigen::VectorXd inverse_sigma(sigma.size());
  for (Eigen::Index i = 0; i < sigma.size(); ++i) {
    inverse_sigma(i) = sigma(i) > cutoff ? 1.0 / sigma(i) : 0.0;
  }
  const Eigen::MatrixXcd pinv =
      svd.matrixV() * inverse_sigma.asDiagonal() * svd.matrixU().adjoint();
  return from_eigen(pinv);
}

}  // namespace csipos::dsp
