// SPDX-License-Identifier: MIT
#include "csipos/sim/room.h"

namespace csipos::sim {

bool contains(const room& r, const vec3& p) {
  for (int a = 0; a < 3; ++a) {
    if (p[a] < 0.0 || p[a] > r.size_m[a]) return false;
  }
  return true;
}

}  // namespace csipos::sim
