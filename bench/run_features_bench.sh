#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Feature-extraction throughput: csipos kernels (Google Benchmark, 1 and 2 threads) next to the
# NumPy peer (bench/peers/features_peer.py) in the same session, medians of RUNS runs, and the
# fraction of the roofline (FLOPs per AP-sample / the cgemm rate measured on the same shape).
#   bash bench/run_features_bench.sh [BUILD_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
runs=${RUNS:-5}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

"$build/bench/bench_features" --benchmark_repetitions="$runs" --benchmark_report_aggregates_only=true \
  --benchmark_format=json > "$work/csipos.json" 2>/dev/null
for ((i = 0; i < runs; i++)); do
  # The peer's NumPy runs OpenBLAS too; OPENBLAS_CORETYPE is left as the machine sets it, as for csipos.
  /usr/bin/python3 "$here/peers/features_peer.py" --samples 4096 >> "$work/peer.jsonl"
done

/usr/bin/python3 - "$work/csipos.json" "$work/peer.jsonl" <<'PY'
import json, statistics, sys
bench = json.load(open(sys.argv[1]))["benchmarks"]
med = {b["run_name"]: b for b in bench if b.get("aggregate_name") == "median"}
peer = {}
for line in open(sys.argv[2]):
    r = json.loads(line)
    peer.setdefault(r["type"], []).append(r["samples_per_s"])
gemm2 = med["bm_cgemm_rate/2/real_time"]["GFLOP/s"]
gemm1 = med["bm_cgemm_rate/1/real_time"]["GFLOP/s"]
# FLOPs per AP-sample (MR = 4, MT = 2, |Omega| = 242, C = 64): LS cgemm 8 * 8 * 64 * 242; each
# 1024-point complex FFT 5 N log2 N; |.|^2, [Re; Im] and the norm ~ 4 * 4096.
fft = 5 * 1024 * 10
flops = {
    "autocorr_ls": 8 * 8 * 64 * 242 + 4 * fft + 4 * 4096,
    "autocorr_ifft": 8 * 5 * 256 * 8 + 4 * fft + 4 * 4096,
    "autocorr_freq": 2 * 7 * 4 * 242 * 8 + 2 * 8 * 5 * 256 * 8 + 4 * 4096,
    "beamspace_ls": 8 * 8 * 64 * 242 + 2 * 64 * 4 * 4 * 8 + 3 * 512,
}
print(f"feature extraction, MR = 4, MT = 2, W = 256, C = 64; medians of {len(next(iter(peer.values())))} runs")
print(f"cgemm on the LS shape: {gemm1:.0f} GFLOP/s (1 thread), {gemm2:.0f} GFLOP/s (2 threads)")
print(f"{'type':<15}{'csipos 1 thr':>14}{'csipos 2 thr':>14}{'NumPy peer':>12}{'ratio (2 thr)':>15}{'roofline':>10}")
for t in ["autocorr_ls", "autocorr_ifft", "autocorr_freq", "beamspace_ls"]:
    c1 = med[f"bm_extract/{t}/1/real_time"]["items_per_second"]
    c2 = med[f"bm_extract/{t}/2/real_time"]["items_per_second"]
    p = statistics.median(peer[t])
    roof = gemm2 * 1e9 / flops[t]
    print(f"{t:<15}{c1:>12.0f}/s{c2:>12.0f}/s{p:>10.0f}/s{c2 / p:>14.1f}x{100 * c2 / roof:>9.0f}%")
print("(AP-samples/s; roofline = measured 2-thread cgemm rate / FLOPs per sample)")
PY
