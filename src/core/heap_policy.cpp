// SPDX-License-Identifier: MIT
#include "csipos/core/heap_policy.h"

#include <malloc.h>

namespace csipos {

void use_reusable_heap() {
  mallopt(M_MMAP_THRESHOLD, 256 * 1024 * 1024);
  mallopt(M_TRIM_THRESHOLD, 512 * 1024 * 1024);
}

}  // namespace csipos
