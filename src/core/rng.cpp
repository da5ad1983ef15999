// SPDX-License-Identifier: MIT
#include "csipos/core/rng.h"

#include "csipos/core/units.h"

#include <cmath>

namespace csipos {

namespace {

// Ziggurat tables for the standard normal (Marsaglia & Tsang 2000, 128 layers).
struct ziggurat_tables {
  static constexpr double tail_start = 3.442619855899;
  static constexpr double layer_area = 9.91256303526217e-3;
  static constexpr double scale = 2147483648.0;  // 2^31: values are signed 32-bit integers
  std::uint32_t k[128];
  double w[128];
  double f[128];

  ziggurat_tables() {
    double d = tail_start, t = tail_start;
    const double q = layer_area / std::exp(-0.5 * d * d);
    k[0] = static_cast<std::uint32_t>((d / q) * scale);
    k[1] = 0;
    w[0] = q / scale;
    w[127] = d / scale;
    f[0] = 1.0;
    f[127] = std::exp(-0.5 * d * d);
    for (int i = 126; i >= 1; --i) {
      d = std::sqrt(-2.0 * std::log(layer_area / d + std::exp(-0.5 * d * d)));
      k[i + 1] = static_cast<std::uint32_t>((d / t) * scale);
      t = d;
      f[i] = std::exp(-0.5 * d * d);
      w[i] = d / scale;
    }
  }
};

const ziggurat_tables& tables() {
  static const ziggurat_tables t;
  return t;
}

}  // namespace

double rng::normal() {
  const auto& z = tables();
  for (;;) {
    const std::uint64_t bits = (*this)();
    const auto layer = static_cast<unsigned>(bits & 127u);
    const auto value = static_cast<std::int32_t>(static_cast<std::uint32_t>(bits >> 32));
    const std::uint32_t magnitude =
        value < 0 ? 0u - static_cast<std::uint32_t>(value) : static_cast<std::uint32_t>(value);
    const double x = value * z.w[layer];
    if (magnitude < z.k[layer]) return x;  // inside the layer's rectangle: accept at once
    if (layer == 0) {
      // The tail beyond r, sampled by Marsaglia's exponential method; 1 - u is in (0, 1].
      double tail, y;
      do {
        tail = -std::log(1.0 - uniform()) / ziggurat_tables::tail_start;
        y = -std::log(1.0 - uniform());
      } while (y + y < tail * tail);
      return value > 0 ? ziggurat_tables::tail_start + tail : -ziggurat_tables::tail_start - tail;
    }
    // The wedge between rectangle and curve.
    if (z.f[layer] + uniform() * (z.f[layer - 1] - z.f[layer]) < std::exp(-0.5 * x * x)) return x;
  }
}

cf64 rng::complex_normal(double variance) {
  const double sigma = std::sqrt(0.5 * variance);
  const double re = normal();
  return {sigma * re, sigma * normal()};
}

}  // namespace csipos
