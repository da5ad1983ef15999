// SPDX-License-Identifier: MIT
// O(N^2) DFT along each axis in turn, in double precision: the yardstick for the FFTW backend.
#include "csipos/core/check.h"
#include "csipos/core/units.h"
#include "csipos/dsp/dft.h"

#include <cmath>
#include <vector>

namespace csipos::dsp {
namespace {

class dft_reference final : public dft {
 public:
  void transform(std::span<const cf32> in, std::span<cf32> out, std::span<const std::size_t> dims,
                 dft_direction direction) const override {
    CSIPOS_CHECK(!dims.empty());
    std::size_t block = 1;
    for (auto d : dims) {
      CSIPOS_CHECK(d > 0);
      block *= d;
    }
    CSIPOS_CHECK_EQ(in.size(), out.size());
    CSIPOS_CHECK(in.size() % block == 0, "{} elements is not a batch of {}", in.size(), block);
    const double sign = direction == dft_direction::forward ? -1.0 : 1.0;

    std::vector<cf64> work(block), line, transformed;
    for (std::size_t b = 0; b < in.size() / block; ++b) {
      for (std::size_t i = 0; i < block; ++i) work[i] = cf64(in[b * block + i]);
      // Axis a has length n and stride = product of the later dims.
      std::size_t stride = block;
      for (std::size_t axis = 0; axis < dims.size(); ++axis) {
        const std::size_t n = dims[axis];
        stride /= n;
        line.resize(n);
        transformed.resize(n);
        for (std::size_t outer = 0; outer < block / (n * stride); ++outer) {
          for (std::size_t inner = 0; inner < stride; ++inner) {
            const std::size_t base = outer * n * stride + inner;
            for (std::size_t k = 0; k < n; ++k) line[k] = work[base + k * stride];
            for (std::size_t k = 0; k < n; ++k) {
              cf64 sum = 0.0;
              for (std::size_t t = 0; t < n; ++t) {
                // Reduce k*t mod n first so the angle stays small and exact.
                const double angle = sign * two_pi * static_cast<double>((k * t) % n) /
                                     static_cast<double>(n);
                sum += line[t] * cf64(std::cos(angle), std::sin(angle));
              }
              transformed[k] = sum;
            }
            for (std::size_t k = 0; k < n; ++k) work[base + k * stride] = transformed[k];
          }
        }
      }
      for (std::size_t i = 0; i < block; ++i) out[b * block + i] = cf32(work[i]);
    }
  }
};

}  // namespace

std::unique_ptr<dft> make_dft_reference() { return std::make_unique<dft_reference>(); }

}  // namespace csipos::dsp
