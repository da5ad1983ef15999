// SPDX-License-Identifier: MIT
// Process-wide allocator policy for csipos programs (the CLI and the benchmarks that measure it).
#pragma once

namespace csipos {

/// Raises glibc malloc's mmap threshold (256 MiB) and trim threshold (512 MiB), so the large,
/// short-lived buffers of training batches and capture rows are reused from the heap instead of
/// being mapped, faulted in and unmapped on every allocation (measured: ~1.5x on training,
/// ~3x on capture parsing). Then reserves the main heap's next 128 MiB (address space only) and
/// marks them for transparent huge pages, as glibc.malloc.hugetlb=1 would: the first touch of a
/// 4 MB buffer costs 2 faults instead of 1,024. Call once at start-up, before any large allocation.
void use_reusable_heap();

/// Every thread allocates from the main heap (glibc's M_ARENA_MAX = 1) instead of an arena of
/// its own: the buffers another thread allocates - the next chunk of CSI read beside the
/// features, a worker's scratch - then come from the huge-page heap above too (`csipos
/// features`: 3,077 page faults a run, 1,200-1,650 with it). For commands whose threads
/// allocate once per buffer (`csipos features`); not for training or a server, whose threads
/// allocate all the time and would contend for the one arena. Call before any thread starts:
/// a thread that has allocated keeps its arena.
void use_one_arena();

}  // namespace csipos
