// SPDX-License-Identifier: MIT
#include "csipos/nn/dense_network.h"

#include "csipos/core/check.h"
#include "csipos/core/error.h"
#include "csipos/core/half.h"
#include "csipos/dsp/gemm.h"

#include <immintrin.h>

// The AVX2 kernel is compiled for that target only and picked at run time; its internal
// helpers pass __m256 by value, which is what -Wpsabi warns about (no ABI boundary here).
#pragma GCC diagnostic ignored "-Wpsabi"

#include <algorithm>
#include <cmath>
#include <type_traits>

namespace csipos::nn {

std::string to_string(weight_precision precision) {
  return precision == weight_precision::f32 ? "f32" : "f16";
}

weight_precision weight_precision_from_string(const std::string& name) {
  if (name == "f32") return weight_precision::f32;
  if (name == "f16") return weight_precision::f16;
  raise("unknown weight precision '{}'; must be f32 or f16", name);
}

namespace {

void gemv_rows_f16_scalar(const std::uint16_t* w, const float* x, const float* b, float* y,
                          std::size_t r0, std::size_t r1, std::size_t cols) {
  for (std::size_t r = r0; r < r1; ++r) {
    const std::uint16_t* row = w + r * cols;
    float s = 0.0f;
    for (std::size_t c = 0; c < cols; ++c) s += half_bits_to_float(row[c]) * x[c];
    y[r] = s + b[r];
  }
}

__attribute__((target("avx2,fma,f16c"), always_inline)) inline float horizontal_sum(__m256 v) {
  const __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  const __m128 t = _mm_add_ps(s, _mm_movehl_ps(s, s));
  return _mm_cvtss_f32(_mm_add_ss(t, _mm_shuffle_ps(t, t, 1)));
}

__attribute__((target("avx2,fma,f16c"), always_inline)) inline __m256 load_half8(const std::uint16_t* p) {
  return _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)));
}

// Four rows at a time, 16 columns per step with two accumulators per row: eight independent
// FMA chains keep the FMA units busy while the loads stream the (half-size) weights.
__attribute__((target("avx2,fma,f16c"))) void gemv_rows_f16_avx2(
    const std::uint16_t* w, const float* x, const float* b, float* y, std::size_t r0,
    std::size_t r1, std::size_t cols) {
  std::size_t r = r0;
  for (; r + 4 <= r1; r += 4) {
    const std::uint16_t* w0 = w + r * cols;
    const std::uint16_t* w1 = w0 + cols;
    const std::uint16_t* w2 = w1 + cols;
    const std::uint16_t* w3 = w2 + cols;
    __m256 a0 = _mm256_setzero_ps(), a1 = a0, a2 = a0, a3 = a0, c0 = a0, c1 = a0, c2 = a0, c3 = a0;
    std::size_t c = 0;
    for (; c + 16 <= cols; c += 16) {
      const __m256 xa = _mm256_loadu_ps(x + c), xb = _mm256_loadu_ps(x + c + 8);
      a0 = _mm256_fmadd_ps(load_half8(w0 + c), xa, a0);
      c0 = _mm256_fmadd_ps(load_half8(w0 + c + 8), xb, c0);
      a1 = _mm256_fmadd_ps(load_half8(w1 + c), xa, a1);
      c1 = _mm256_fmadd_ps(load_half8(w1 + c + 8), xb, c1);
      a2 = _mm256_fmadd_ps(load_half8(w2 + c), xa, a2);
      c2 = _mm256_fmadd_ps(load_half8(w2 + c + 8), xb, c2);
      a3 = _mm256_fmadd_ps(load_half8(w3 + c), xa, a3);
      c3 = _mm256_fmadd_ps(load_half8(w3 + c + 8), xb, c3);
    }
    float s[4] = {horizontal_sum(_mm256_add_ps(a0, c0)), horizontal_sum(_mm256_add_ps(a1, c1)),
                  horizontal_sum(_mm256_add_ps(a2, c2)), horizontal_sum(_mm256_add_ps(a3, c3))};
    for (; c < cols; ++c) {
      s[0] += half_bits_to_float(w0[c]) * x[c];
      s[1] += half_bits_to_float(w1[c]) * x[c];
      s[2] += half_bits_to_float(w2[c]) * x[c];
      s[3] += half_bits_to_float(w3[c]) * x[c];
    }
    for (int i = 0; i < 4; ++i) y[r + static_cast<std::size_t>(i)] = s[i] + b[r + static_cast<std::size_t>(i)];
  }
  gemv_rows_f16_scalar(w, x, b, y, r, r1, cols);
}

template <typename W>
float weight_value(W v) {
  if constexpr (std::is_same_v<W, float>) {
    return v;
  } else {
    return half_bits_to_float(v);
  }
}

template <typename W>
__attribute__((target("avx2,fma,f16c"), always_inline)) inline __m256 load_weight8(const W* p) {
  if constexpr (std::is_same_v<W, float>) {
    return _mm256_loadu_ps(p);
  } else {
    return load_half8(p);
  }
}

// y[r, j..j+R) += for R = 1 or 2 weight rows (w0, w1) against NB = 1..4 rows of x (stride cols):
// every weight loaded once feeds NB FMAs, and the R NB accumulators are independent chains.
template <typename W, int R, int NB>
__attribute__((target("avx2,fma,f16c"), always_inline)) inline void small_batch_block(
    const W* w0, const W* w1, const float* x, std::size_t cols, float* y, std::size_t y_stride) {
  __m256 a[R][NB];
  for (int i = 0; i < R; ++i) {
    for (int r = 0; r < NB; ++r) a[i][r] = _mm256_setzero_ps();
  }
  std::size_t c = 0;
  for (; c + 8 <= cols; c += 8) {
    const __m256 v0 = load_weight8(w0 + c);
    const __m256 v1 = R == 2 ? load_weight8(w1 + c) : v0;
    for (int r = 0; r < NB; ++r) {
      const __m256 xv = _mm256_loadu_ps(x + static_cast<std::size_t>(r) * cols + c);
      a[0][r] = _mm256_fmadd_ps(v0, xv, a[0][r]);
      if constexpr (R == 2) a[1][r] = _mm256_fmadd_ps(v1, xv, a[1][r]);
    }
  }
  for (int r = 0; r < NB; ++r) {
    const float* xr = x + static_cast<std::size_t>(r) * cols;
    for (int i = 0; i < R; ++i) {
      const W* w = i == 0 ? w0 : w1;
      float s = horizontal_sum(a[i][r]);
      for (std::size_t t = c; t < cols; ++t) s += weight_value(w[t]) * xr[t];
      y[static_cast<std::size_t>(r) * y_stride + static_cast<std::size_t>(i)] = s;
    }
  }
}

template <typename W, int R>
__attribute__((target("avx2,fma,f16c"), always_inline)) inline void small_batch_rows(const W* w0, const W* w1, const float* x,
                                                                                     std::size_t n, std::size_t cols, float* y,
                                                                                     std::size_t rows) {
  std::size_t r = 0;
  for (; r + 4 <= n; r += 4) small_batch_block<W, R, 4>(w0, w1, x + r * cols, cols, y + r * rows, rows);
  switch (n - r) {
    case 3: small_batch_block<W, R, 3>(w0, w1, x + r * cols, cols, y + r * rows, rows); break;
    case 2: small_batch_block<W, R, 2>(w0, w1, x + r * cols, cols, y + r * rows, rows); break;
    case 1: small_batch_block<W, R, 1>(w0, w1, x + r * cols, cols, y + r * rows, rows); break;
    default: break;
  }
}

// Output units [j0, j1) of y [n, rows] = x [n, cols] W^T: two weight rows at a time, each pair
// against every row of x while the pair is in L1, so W streams from memory once per call.
template <typename W>
__attribute__((target("avx2,fma,f16c"))) void small_batch_units_avx2(const W* w, const float* x, std::size_t n, std::size_t cols,
                                                                     float* y, std::size_t rows, std::size_t j0, std::size_t j1) {
  std::size_t j = j0;
  for (; j + 2 <= j1; j += 2) small_batch_rows<W, 2>(w + j * cols, w + (j + 1) * cols, x, n, cols, y + j, rows);
  if (j < j1) small_batch_rows<W, 1>(w + j * cols, nullptr, x, n, cols, y + j, rows);
}

template <typename W>
void small_batch_units_scalar(const W* w, const float* x, std::size_t n, std::size_t cols, float* y, std::size_t rows,
                              std::size_t j0, std::size_t j1) {
  for (std::size_t r = 0; r < n; ++r) {
    for (std::size_t j = j0; j < j1; ++j) {
      float s = 0.0f;
      for (std::size_t c = 0; c < cols; ++c) s += weight_value(w[j * cols + c]) * x[r * cols + c];
      y[r * rows + j] = s;
    }
  }
}

bool has_avx2_f16c() {
  static const bool yes = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
                          __builtin_cpu_supports("f16c");
  return yes;
}

void bias_relu_rows(std::span<float> y, std::size_t n, const dense_layer& layer) {
  for (std::size_t i = 0; i < n; ++i) {
    float* row = y.data() + i * layer.out;
    for (std::size_t o = 0; o < layer.out; ++o) {
      const float v = row[o] + layer.bias[o];
      row[o] = layer.relu ? std::max(v, 0.0f) : v;
    }
  }
}

void softmax_rows(std::span<float> y, std::size_t n, std::size_t k) {
  for (std::size_t i = 0; i < n; ++i) {
    float* row = y.data() + i * k;
    const float top = *std::max_element(row, row + k);
    double sum = 0.0;
    for (std::size_t j = 0; j < k; ++j) sum += (row[j] = std::exp(row[j] - top));
    const auto inv = static_cast<float>(1.0 / sum);
    for (std::size_t j = 0; j < k; ++j) row[j] *= inv;
  }
}

}  // namespace

void gemv_f16(std::span<const std::uint16_t> weight, std::span<const float> x,
              std::span<const float> bias, std::span<float> y, int threads) {
  const std::size_t rows = y.size(), cols = x.size();
  CSIPOS_CHECK_EQ(weight.size(), rows * cols);
  CSIPOS_CHECK_EQ(bias.size(), rows);
  CSIPOS_CHECK(threads >= 1);
  const auto kernel = has_avx2_f16c() ? gemv_rows_f16_avx2 : gemv_rows_f16_scalar;
  // Row blocks of 4 so each thread runs the 4-row kernel; small layers stay on one thread
  // (a fork costs more than the product).
  const auto parts = static_cast<std::size_t>(rows * cols >= (1u << 16) ? threads : 1);
  const std::size_t block = (rows / 4 + parts - 1) / parts * 4;
#pragma omp parallel for num_threads(static_cast<int>(parts)) schedule(static)
  for (std::size_t p = 0; p < parts; ++p) {
    const std::size_t r0 = std::min(rows, p * block);
    const std::size_t r1 = p + 1 == parts ? rows : std::min(rows, r0 + block);
    kernel(weight.data(), x.data(), bias.data(), y.data(), r0, r1, cols);
  }
}

namespace {

template <typename W>
void small_batch_product(std::span<const W> weight, std::span<const float> x, std::size_t n, std::span<float> y, int threads) {
  CSIPOS_CHECK(n >= 1 && threads >= 1);
  CSIPOS_CHECK_EQ(x.size() % n, 0u);
  CSIPOS_CHECK_EQ(y.size() % n, 0u);
  const std::size_t cols = x.size() / n, rows = y.size() / n;
  CSIPOS_CHECK_EQ(weight.size(), rows * cols);
  const auto kernel = has_avx2_f16c() ? small_batch_units_avx2<W> : small_batch_units_scalar<W>;
  // Blocks of output units per thread (even-sized, so each runs the two-row kernel); small
  // layers on one thread (a fork costs more than the product).
  const auto parts = static_cast<std::size_t>(rows * cols * n >= (1u << 16) ? threads : 1);
  const std::size_t block = (rows / 2 + parts - 1) / parts * 2;
#pragma omp parallel for num_threads(static_cast<int>(parts)) schedule(static)
  for (std::size_t p = 0; p < parts; ++p) {
    const std::size_t j0 = std::min(rows, p * block);
    const std::size_t j1 = p + 1 == parts ? rows : std::min(rows, j0 + block);
    kernel(weight.data(), x.data(), n, cols, y.data(), rows, j0, j1);
  }
}

}  // namespace

void small_batch_gemm(std::span<const float> weight, std::span<const float> x, std::size_t n, std::span<float> y, int threads) {
  small_batch_product(weight, x, n, y, threads);
}

void small_batch_gemm(std::span<const std::uint16_t> weight_f16, std::span<const float> x, std::size_t n, std::span<float> y,
                      int threads) {
  small_batch_product(weight_f16, x, n, y, threads);
}

dense_network::dense_network(std::vector<dense_layer> layers, output_kind output,
                             weight_precision precision)
    : layers_(std::move(layers)), output_(output), precision_(precision) {
  if (layers_.empty()) raise("dense_network: no layers");
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    auto& l = layers_[i];
    if (l.in == 0 || l.out == 0 || l.weight.size() != l.in * l.out || l.bias.size() != l.out) {
      raise("dense_network: layer {} has {} weights and {} biases for {} x {}", i, l.weight.size(),
            l.bias.size(), l.out, l.in);
    }
    if (i > 0 && layers_[i - 1].out != l.in) {
      raise("dense_network: layer {} takes {} inputs but layer {} gives {}", i, l.in, i - 1,
            layers_[i - 1].out);
    }
  }
  if (precision_ == weight_precision::f16) {
    weight_f16_.resize(layers_.size());
    for (std::size_t i = 0; i < layers_.size(); ++i) {
      auto& l = layers_[i];
      weight_f16_[i].resize(l.weight.size());
      for (std::size_t j = 0; j < l.weight.size(); ++j) {
        weight_f16_[i][j] = float_to_half_bits(l.weight[j]);
        l.weight[j] = half_bits_to_float(weight_f16_[i][j]);  // the batched path sees the same values
      }
    }
  }
}

std::size_t dense_network::weight_bytes() const {
  std::size_t n = 0;
  for (const auto& l : layers_) n += l.weight.size();
  return n * (precision_ == weight_precision::f16 ? 2 : 4);
}

void dense_network::forward(std::span<const float> features, std::size_t n, std::span<float> outputs,
                            int threads) const {
  CSIPOS_CHECK(!layers_.empty());
  CSIPOS_CHECK_EQ(features.size(), n * num_features());
  CSIPOS_CHECK_EQ(outputs.size(), n * num_outputs());
  CSIPOS_CHECK(threads >= 1);
  if (n == 0) return;
  std::size_t widest = 0;
  for (const auto& l : layers_) widest = std::max(widest, l.out);
  // Ping-pong buffers; thread_local so repeated batch-1 calls do not allocate.
  thread_local std::vector<float> ping, pong;
  ping.resize(n * widest);
  pong.resize(n * widest);
  const dsp::blas_thread_scope blas_threads(n > 1 || precision_ == weight_precision::f32 ? threads : 1);
  std::span<const float> in = features;
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    const auto& l = layers_[i];
    const bool last = i + 1 == layers_.size();
    std::span<float> out = last ? outputs : std::span<float>(i % 2 == 0 ? ping : pong).first(n * l.out);
    if (n == 1 && precision_ == weight_precision::f16) {
      gemv_f16(weight_f16_[i], in, l.bias, out, threads);
      if (l.relu) {
        for (auto& v : out) v = std::max(v, 0.0f);
      }
    } else if (n > 1 && n <= small_batch_limit && has_avx2_f16c()) {  // (without AVX2, sgemm is the faster of the two)
      if (precision_ == weight_precision::f16) {
        small_batch_gemm(weight_f16_[i], in, n, out, threads);
      } else {
        small_batch_gemm(l.weight, in, n, out, threads);
      }
      bias_relu_rows(out, n, l);
    } else {
      dsp::gemm_f32_bt(n, l.out, l.in, in, l.weight, out);
      bias_relu_rows(out, n, l);
    }
    in = out;
  }
  if (output_ == output_kind::probmap) softmax_rows(outputs, n, num_outputs());
}

}  // namespace csipos::nn
