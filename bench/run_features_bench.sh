#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Feature-extraction kernels (MR = 4, MT = 2, W = 256, C = 64), AP-samples/s, medians of RUNS:
#   - csipos on 1 and 2 threads (bench_features, Google Benchmark);
#   - the fair NumPy/SciPy peer (bench/peers/features_peer.py: complex64, SciPy FFT, warm-up),
#     with csipos's allocator policy and huge-page heap, on 1 and 2 threads; its best is the one compared;
#   - the limit of each type on this machine, measured in the same run: the sum over its stages
#     of FLOPs / the stage's rate on its own shape (cgemm, in-cache FFTW on each FFT's shape)
#     plus the bytes moved (16 KB of CSI in, the features out) / the STREAM-like copy rate.
# Prints a markdown section (bench/run_all.sh collects it into bench/results.md).
#   bash bench/run_features_bench.sh [BUILD_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
runs=${RUNS:-5}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# The same heap for both sides: csipos sets it with mallopt (core/heap_policy.h).
export MALLOC_MMAP_THRESHOLD_=268435456 MALLOC_TRIM_THRESHOLD_=536870912
# And the peers' heap in transparent huge pages, as csipos marks its own (core/heap_policy.cpp):
# a fresh 4 MB buffer then costs 2 page faults instead of 1,024. Only the peers get it: csipos
# runs as a user runs it.
peer_env=(env GLIBC_TUNABLES=glibc.malloc.hugetlb=1)

"$build/bench/bench_features" --benchmark_repetitions="$runs" --benchmark_report_aggregates_only=true \
  --benchmark_format=json > "$work/csipos.json" 2> "$work/bench.err" || { cat "$work/bench.err" >&2; exit 1; }
/usr/bin/python3 "$here/peers/features_peer.py" --check > /dev/null
for ((i = 0; i < runs; i++)); do
  for t in 1 2; do "${peer_env[@]}" /usr/bin/python3 "$here/peers/features_peer.py" --samples 4096 --threads "$t" >> "$work/peer.jsonl"; done
done

PYTHONPATH="$here" /usr/bin/python3 - "$work/csipos.json" "$work/peer.jsonl" "$runs" <<'PY'
import json, statistics, sys
from feature_limits import medians_by_name, rates, seconds_per_sample, short_fft_rates
med = medians_by_name(json.load(open(sys.argv[1])))
peer = {}
for line in open(sys.argv[2]):
    r = json.loads(line)
    peer.setdefault((r["type"], r["threads"]), []).append(r["samples_per_s"])
gemm, fft2, fft1, copy = rates(med)
fft128, fft8 = short_fft_rates(med)
print(f"## Feature extraction kernels (AP-samples/s, MR = 4, MT = 2, W = 256, C = 64; medians of {sys.argv[3]})\n")
print(f"Rates measured in the same run: cgemm on the LS shape {gemm / 1e9:.0f} GFLOP/s, FFTW (in cache, 5 N log2 N) "
      f"8 x 128 2-D {fft2 / 1e9:.1f}, 256-point {fft1 / 1e9:.1f}, 128-point {fft128 / 1e9:.1f} and 8-point {fft8 / 1e9:.1f} "
      f"GFLOP/s, copy {copy / 1e9:.1f} GB/s, all on 2 threads.\n")
print("| type | csipos 1 thr | csipos 2 thr | fair peer (best of 1, 2 thr) | ratio | limit on 2 cores | csipos / limit | peer / limit |")
print("|---|---|---|---|---|---|---|---|")
for t in ["autocorr_ls", "autocorr_ifft", "autocorr_freq", "beamspace_ls"]:
    c1 = med[f"bm_extract/{t}/1/real_time"]["items_per_second"]
    c2 = med[f"bm_extract/{t}/2/real_time"]["items_per_second"]
    p = {th: statistics.median(peer[(t, th)]) for th in (1, 2)}
    best = max(p, key=p.get)
    lim = 1 / seconds_per_sample(t, med)
    print(f"| {t} | {c1:,.0f} | {c2:,.0f} | {p[best]:,.0f} ({best} thr) | {c2 / p[best]:.1f}x | {lim:,.0f} | "
          f"{100 * c2 / lim:.0f} % | {100 * p[best] / lim:.0f} % |")
print("\nThe limit adds each stage's time at its own measured rate (bench/feature_limits.py); the peer's "
      "figure is its best of 1 and 2 threads. The limit is that of the algorithm csipos runs (its stages and their FLOPs, "
      "the autocorrelation's without the zero padding's redundant FFT work, autocorr-freq's lags 0..MR-1 only, the negative "
      "ones being their conjugates: features/autocorrelation.h). The rates move between runs on a shared VM (the cgemm rate "
      "by up to 1.7x), and with them the limits; the ratios to the peer are measured side by side.")
PY
