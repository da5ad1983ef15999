#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# What a user waits for at the command line, process start to exit, medians of RUNS runs:
#   - start-up: `csipos --version`, `csipos inspect` (the front end, no LibTorch) next to
#     `csipos-model --version` (what every command paid before the split: LibTorch's loading);
#   - `csipos features` file to file on 4,000 rows of lab-los (one AP, 4 x 2, VHT80) next to the
#     NumPy + h5py peer doing the same file to file (bench/peers/features_peer.py --in/--out, its
#     interpreter and imports included), and the kernel's own rate on 2 threads (bench_features),
#     the limit a file-to-file run can approach.
#   bash bench/run_cli_bench.sh [BUILD_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
runs=${RUNS:-7}
csipos=$build/apps/csipos/csipos
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

"$csipos" simulate --scenario lab-los --out "$work/lab" --train 1 --test 4000 >/dev/null 2>&1
"$build/bench/bench_features" --benchmark_filter='bm_extract/(autocorr_ls|autocorr_freq)/2' \
  --benchmark_repetitions=3 --benchmark_report_aggregates_only=true --benchmark_format=json \
  > "$work/kernel.json" 2>/dev/null

/usr/bin/python3 - "$csipos" "$build/apps/csipos/csipos-model" "$work" "$here/peers/features_peer.py" "$runs" <<'PY'
import json, statistics, subprocess, sys, time
csipos, model, work, peer, runs = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4], int(sys.argv[5])
test = f"{work}/lab/test.h5"

def wall(cmd):
    t = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t

def median(cmd):
    wall(cmd)  # warm the page cache
    return statistics.median(wall(cmd) for _ in range(runs))

print(f"start-up, process start to exit, median of {runs} [ms]")
for name, cmd in [("csipos --version", [csipos, "--version"]),
                  ("csipos inspect test.h5", [csipos, "inspect", test]),
                  ("csipos-model --version (LibTorch loaded)", [model, "--version"])]:
    print(f"  {name:<42}{1000 * median(cmd):8.1f}")

kernel = {b["run_name"].split("/")[1]: b["items_per_second"] for b in json.load(open(f"{work}/kernel.json"))["benchmarks"]
          if b.get("aggregate_name") == "median"}
print(f"features on 4,000 rows (AP-samples/s), file to file, median of {runs}")
print(f"  {'type':<15}{'csipos':>10}{'NumPy peer':>12}{'ratio':>8}{'kernel, 2 thr':>15}{'of kernel':>11}")
for t, k in [("autocorr", "autocorr_ls"), ("autocorr-freq", "autocorr_freq")]:
    c = median([csipos, "features", "--in", test, "--out", f"{work}/c.h5", "--type", t])
    p = median(["/usr/bin/python3", peer, "--in", test, "--out", f"{work}/p.h5", "--type", t])
    print(f"  {t:<15}{4000 / c:>10.0f}{4000 / p:>12.0f}{p / c:>7.1f}x{kernel[k]:>15.0f}{100 * 4000 / c / kernel[k]:>10.0f}%")
PY
