// SPDX-License-Identifier: MIT
#include "csipos/core/heap_policy.h"

#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>

namespace csipos {
namespace {

constexpr std::size_t mib = std::size_t{1} << 20;
constexpr std::uintptr_t huge_page = 2 * mib;

// The main heap's next `bytes` are reserved now (one brk, address space only) and marked for
// transparent huge pages, as glibc's own `glibc.malloc.hugetlb=1` tunable would: a 4 MB buffer
// then costs 2 page faults instead of 1,024 (16 us each on the 2-core VM, measured by
// bench/run_cli_bench.sh: a tenth of `csipos features`). Where THP is off ("never"), the
// advice has no effect.
void reserve_huge_page_heap(std::size_t bytes) {
  mallopt(M_TOP_PAD, static_cast<int>(bytes));
  auto* before = static_cast<char*>(sbrk(0));
  // Larger than the free top of the heap, so malloc extends it by the request plus the pad.
  void* volatile probe = std::malloc(mallinfo2().keepcost + mib);
  std::free(probe);
  auto* after = static_cast<char*>(sbrk(0));
  mallopt(M_TOP_PAD, 128 * 1024);  // back to glibc's default for later growth
  const auto lo = (reinterpret_cast<std::uintptr_t>(before) + huge_page - 1) & ~(huge_page - 1);
  const auto hi = reinterpret_cast<std::uintptr_t>(after) & ~(huge_page - 1);
  if (hi > lo) madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
}

}  // namespace

void use_one_arena() { mallopt(M_ARENA_MAX, 1); }

void use_reusable_heap() {
  mallopt(M_MMAP_THRESHOLD, 256 * 1024 * 1024);
  mallopt(M_TRIM_THRESHOLD, 512 * 1024 * 1024);
  reserve_huge_page_heap(128 * mib);
}

}  // namespace csipos
