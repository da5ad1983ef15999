// SPDX-License-Identifier: MIT
#include "csipos/dsp/partial_dft_inverse.h"

#include "csipos/core/check.h"
#include "csipos/core/units.h"

#include <Eigen/Dense>

#include <cmath>
#include <vector>

namespace csipos::dsp {
namespace {

using matrix = Eigen::Matrix<cf64, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Largest condition number of D served by the closed form: its error grows as cond^2 * eps
// (2e-12 here), far below the float32 the operator is applied in.
constexpr double max_condition = 100;

}  // namespace

complex_matrix partial_dft_pseudo_inverse(std::span<const long> tone_numbers, int fft_size, int first_tap,
                                          int num_taps) {
  const long w = fft_size;
  const std::size_t j_count = tone_numbers.size(), c = static_cast<std::size_t>(num_taps);
  CSIPOS_CHECK(w >= 1 && num_taps >= 1 && c <= j_count && j_count <= static_cast<std::size_t>(w),
               "{} taps of {} tones of a {}-point DFT", num_taps, j_count, fft_size);
  // The W-th roots of unity, exp(-i 2 pi r / W), and each tone's residue modulo W.
  std::vector<cf64> root(static_cast<std::size_t>(w));
  for (long r = 0; r < w; ++r) root[static_cast<std::size_t>(r)] = std::polar(1.0, -two_pi * static_cast<double>(r) / static_cast<double>(w));
  auto residue = [w](long s) { return ((s % w) + w) % w; };
  std::vector<char> used(static_cast<std::size_t>(w), 0);
  std::vector<long> kept(j_count), left_out;
  for (std::size_t j = 0; j < j_count; ++j) {
    kept[j] = residue(tone_numbers[j]);
    CSIPOS_CHECK(!used[static_cast<std::size_t>(kept[j])], "tone {} appears twice modulo {}", tone_numbers[j], w);
    used[static_cast<std::size_t>(kept[j])] = 1;
  }
  for (long r = 0; r < w; ++r) {
    if (!used[static_cast<std::size_t>(r)]) left_out.push_back(r);
  }
  // sum_k exp(-i 2 pi d (first_tap + k) / W) for a tone difference d, by exact integer angles:
  // a function of d modulo W, so tabulated once (W C terms instead of (U + J) U C).
  std::vector<cf64> tap_sums(static_cast<std::size_t>(w));
  for (long d = 0; d < w; ++d) {
    cf64 sum = 0.0;
    for (std::size_t k = 0; k < c; ++k) sum += root[static_cast<std::size_t>(residue(d * (first_tap + static_cast<long>(k))))];
    tap_sums[static_cast<std::size_t>(d)] = sum;
  }
  auto tap_sum = [&](long d) { return tap_sums[static_cast<std::size_t>(residue(d))]; };
  const std::size_t u = left_out.size();
  // S = W I - E E^H [U, U] and E D^H [U, J].
  matrix s(u, u), e_dh(u, j_count);
  for (std::size_t a = 0; a < u; ++a) {
    for (std::size_t b = 0; b < u; ++b) s(a, b) = (a == b ? static_cast<double>(w) : 0.0) - tap_sum(left_out[a] - left_out[b]);
    for (std::size_t j = 0; j < j_count; ++j) e_dh(a, j) = tap_sum(left_out[a] - kept[j]);
  }
  // The eigenvalues of S are W minus those of E E^H: the squared singular values of D below W
  // (and W itself, U - C times, where E has more rows than columns). W bounds the largest
  // singular value squared, so cond(D)^2 <= W / min eig(S).
  if (u > 0) {
    const Eigen::SelfAdjointEigenSolver<matrix> eig(s, Eigen::EigenvaluesOnly);
    if (eig.eigenvalues().minCoeff() * max_condition * max_condition < static_cast<double>(w)) {
      complex_matrix d(j_count, c);
      for (std::size_t j = 0; j < j_count; ++j) {
        for (std::size_t k = 0; k < c; ++k) d(j, k) = root[static_cast<std::size_t>(residue(kept[j] * (first_tap + static_cast<long>(k))))];
      }
      return pseudo_inverse(d);
    }
  }
  // X = S^-1 E D^H, then pinv(D)[k, j] = (conj(D[j, k]) + sum_a conj(E[a, k]) X[a, j]) / W.
  const matrix x = u > 0 ? matrix(s.llt().solve(e_dh)) : matrix(0, j_count);
  complex_matrix p(c, j_count);
  const double inv_w = 1.0 / static_cast<double>(w);
  std::vector<cf64> conj_e(u);  // conj(E[a, k]) of the current tap
  for (std::size_t k = 0; k < c; ++k) {
    const long tap = first_tap + static_cast<long>(k);
    for (std::size_t a = 0; a < u; ++a) conj_e[a] = std::conj(root[static_cast<std::size_t>(residue(left_out[a] * tap))]);
    for (std::size_t j = 0; j < j_count; ++j) {
      cf64 v = std::conj(root[static_cast<std::size_t>(residue(kept[j] * tap))]);
      for (std::size_t a = 0; a < u; ++a) v += conj_e[a] * x(a, j);
      p(k, j) = v * inv_w;
    }
  }
  return p;
}

}  // namespace csipos::dsp
