#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# What a user waits for at the command line, process start to exit, medians of RUNS runs:
#   - start-up: `csipos --version`, `csipos inspect` (the front end, no LibTorch) next to
#     `csipos-model --version` (what every command paid before the split: LibTorch's loading);
#   - `csipos features` file to file on 4,000 rows of lab-los (one AP, 4 x 2, VHT80) next to the
#     fair NumPy/SciPy + h5py peer doing the same file to file (bench/peers/features_peer.py
#     --in/--out, its interpreter and imports included, csipos's allocator policy and huge-page
#     heap, best of 1 and 2 threads), and next to what a run could take at best on this machine,
#     measured in this run: the start-up of `csipos --version`, the 4,000 rows at the kernel's own
#     2-thread rate (bench_features), and moving the run's bytes through the page cache with no
#     feature work (bench/feature_limits.py, file_to_file_floor).
# Prints a markdown section (bench/run_all.sh collects it into bench/results.md).
#   bash bench/run_cli_bench.sh [BUILD_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
runs=${RUNS:-7}
csipos=$build/apps/csipos/csipos
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export MALLOC_MMAP_THRESHOLD_=268435456 MALLOC_TRIM_THRESHOLD_=536870912
# And the peers' heap in transparent huge pages, as csipos marks its own (core/heap_policy.cpp):
# a fresh 4 MB buffer then costs 2 page faults instead of 1,024. Only the peers get it: csipos
# runs as a user runs it.

"$csipos" simulate --scenario lab-los --out "$work/lab" --train 1 --test 4000 >/dev/null 2>&1
"$build/bench/bench_features" --benchmark_filter="bm_extract/(autocorr_ls|autocorr_freq)/2/" \
  --benchmark_repetitions=3 --benchmark_report_aggregates_only=true --benchmark_format=json \
  > "$work/kernel.json" 2> "$work/kernel.err" || { cat "$work/kernel.err" >&2; exit 1; }

PYTHONPATH="$here" /usr/bin/python3 - "$csipos" "$build/apps/csipos/csipos-model" "$work" "$here/peers/features_peer.py" "$runs" <<'PY'
import json, statistics, subprocess, sys, time
from feature_limits import KERNELS, file_to_file_floor, medians_by_name
csipos, model, work, peer, runs = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4], int(sys.argv[5])
test = f"{work}/lab/test.h5"
rows = 4000

def wall(cmd):
    t = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t

def median(cmd):
    wall(cmd)  # warm the page cache
    return statistics.median(wall(cmd) for _ in range(runs))

print(f"## Command line, process start to exit (medians of {runs})\n")
print("| command | ms |\n|---|---|")
startup = {}
for name, cmd in [("csipos --version", [csipos, "--version"]),
                  ("csipos inspect test.h5 (4,000 rows)", [csipos, "inspect", test]),
                  ("csipos-model --version (LibTorch loaded)", [model, "--version"])]:
    startup[name] = median(cmd)
    print(f"| `{name}` | {1000 * startup[name]:.1f} |")

med = medians_by_name(json.load(open(f"{work}/kernel.json")))
print(f"\n## `csipos features` file to file, 4,000 lab-los rows (AP-samples/s, medians of {runs})\n")
print("| type | csipos | fair peer (best of 1, 2 thr) | ratio | kernel, 2 thr | moving the bytes: copy, replace | best run on this machine | csipos / best |")
print("|---|---|---|---|---|---|---|---|")
for t, k in [("autocorr", "autocorr_ls"), ("autocorr-freq", "autocorr_freq")]:
    c = median([csipos, "features", "--in", test, "--out", f"{work}/c.h5", "--type", t])
    p = min(median(["env", "GLIBC_TUNABLES=glibc.malloc.hugetlb=1", "/usr/bin/python3", peer, "--in", test, "--out", f"{work}/p.h5", "--type", t, "--threads", str(th)])
            for th in (1, 2))
    kernel = med[f"bm_extract/{k}/2/real_time"]["items_per_second"]
    copy, replace = file_to_file_floor(test, rows * KERNELS[k] * 4, work, runs)
    best = startup["csipos --version"] + rows / kernel + copy / 2 + replace
    print(f"| {t} | {rows / c:,.0f} | {rows / p:,.0f} | {p / c:.1f}x | {kernel:,.0f} | {1000 * copy:.0f} ms, {1000 * replace:.1f} ms "
          f"| {rows / best:,.0f} ({1000 * best:.0f} ms) | {100 * best / c:.0f} % |")
print("\nThe best run on this machine: the start-up of `csipos --version`, 4,000 rows at the kernel's 2-thread rate, and "
      "the run's bytes moved through the page cache with no feature work (bench/feature_limits.py): a copy on one thread "
      "(reading the 66 MB dataset, writing 66 MB of features to a new file), half of which can run beside the kernel "
      "on each of the 2 cores, then the replace (an unlink of the previous run's output, its pages still dirty). "
      "Each csipos run writes over the previous run's output, as a user's rerun does (csipos exchanges the names and "
      "unlinks the old file, docs/safety.md). The rest of a csipos run is the extractor's construction, the first read "
      "and the last write that nothing overlaps, and the caches and memory bus the kernel shares with the copies "
      "(docs/features.md).")
PY
