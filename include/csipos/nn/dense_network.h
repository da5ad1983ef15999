// SPDX-License-Identifier: MIT
// Inference form of a trained positioning network, free of Torch: the six linear layers with the
// evaluation-mode BatchNorm folded into linear 1 and 2 (BN is then an affine map per unit:
// W' = s W, b' = s (b - mean) + beta, s = gamma / sqrt(var + eps)), ReLU after the first five,
// softmax (probability maps) or nothing (coordinates) at the end.
//
// Why it exists: a batch-1 forward pass reads every weight once and does little else, so its
// latency is memory traffic plus per-operator overhead. This form has no dispatcher, no
// BatchNorm pass and optionally stores the weights in half precision (half the bytes; the
// products and sums stay in float). See docs/training.md, "Inference".
#pragma once

#include "csipos/nn/model.h"

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace csipos::nn {

enum class weight_precision {
  /// Weights as trained (float).
  f32,
  /// Weights rounded to IEEE binary16; arithmetic in float. Batched and batch-1 passes see the
  /// same rounded weights.
  f16,
};

std::string to_string(weight_precision precision);
weight_precision weight_precision_from_string(const std::string& name);
inline void parse(const std::string& name, weight_precision& out) { out = weight_precision_from_string(name); }

/// One affine layer y = W x + b, W row-major [out, in].
struct dense_layer {
  std::size_t in = 0, out = 0;
  std::vector<float> weight;  // [out, in]
  std::vector<float> bias;    // [out]
  bool relu = false;
};

class dense_network {
 public:
  dense_network() = default;
  /// Layers must chain (layer i's out == layer i+1's in); throws csipos::error otherwise.
  dense_network(std::vector<dense_layer> layers, output_kind output, weight_precision precision);

  std::size_t num_features() const { return layers_.empty() ? 0 : layers_.front().in; }
  std::size_t num_outputs() const { return layers_.empty() ? 0 : layers_.back().out; }
  output_kind output() const { return output_; }
  weight_precision precision() const { return precision_; }
  /// Bytes of weights one forward pass reads.
  std::size_t weight_bytes() const;

  /// outputs [n, num_outputs] (PMFs or coordinates) from features [n, num_features], on
  /// `threads` threads (>= 1). n = 1 uses a matrix-vector kernel (OpenBLAS sgemv for f32, a
  /// half-precision AVX2/F16C kernel for f16), 2..small_batch_limit rows small_batch_gemm,
  /// larger batches OpenBLAS sgemm.
  void forward(std::span<const float> features, std::size_t n, std::span<float> outputs,
               int threads = 1) const;

 private:
  std::vector<dense_layer> layers_;
  std::vector<std::vector<std::uint16_t>> weight_f16_;  // per layer, f16 precision only
  output_kind output_ = output_kind::probmap;
  weight_precision precision_ = weight_precision::f32;
};

/// Batches of at most this many rows use small_batch_gemm; larger ones OpenBLAS sgemm.
inline constexpr std::size_t small_batch_limit = 16;

/// y [n, rows] = x [n, cols] W^T (no bias) for a few rows of x, W [rows, cols] row-major as
/// floats or binary16 bits, on `threads` threads: every weight is read once for all n rows.
/// For the live agent's batches (the packets that queued during the last one): OpenBLAS's sgemm
/// packs W before multiplying, which at n = 2 costs more than two matrix-vector products.
void small_batch_gemm(std::span<const float> weight, std::span<const float> x, std::size_t n, std::span<float> y, int threads);
void small_batch_gemm(std::span<const std::uint16_t> weight_f16, std::span<const float> x, std::size_t n, std::span<float> y,
                      int threads);

/// y [rows] = W x + b with W [rows, cols] stored as binary16 bits, on `threads` threads.
/// Exposed for tests and benchmarks.
void gemv_f16(std::span<const std::uint16_t> weight, std::span<const float> x,
              std::span<const float> bias, std::span<float> y, int threads);

}  // namespace csipos::nn
