// SPDX-License-Identifier: MIT
#include "csipos/fusion/transfer.h"

namespace csipos::fusion {

std::size_t transfer_reals(method m, std::size_t num_grid_points, std::size_t num_maps, int num_dims) {
  const auto d = static_cast<std::size_t>(num_dims);
  switch (m) {
    case method::averaging: return d * num_maps;
    case method::probability_conflation:
    case method::nn_fusion: return num_grid_points * num_maps;
    case method::gaussian_conflation: return 2 * d * num_maps;
    case method::gaussian_conflation_full: return (d + d * (d + 1) / 2) * num_maps;
  }
  return 0;
}

}  // namespace csipos::fusion
