#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# End-to-end inference, CSI -> features -> 4 networks -> Gaussian conflation -> position, on the
# two-AP living room (2 APs x 2 TX antennas = 4 per-(AP, TX) networks, default widths, compact
# offset-invariant features), medians of RUNS runs:
#   - csipos (bench_locate: model::locator, f32 and f16 weights), best of 1 and 2 threads;
#   - the fair NumPy/SciPy + PyTorch peer (bench/peers/locate_peer.py: complex64 features with
#     SciPy's FFT, checked against csipos's feature file; BatchNorm folded, addmv at batch 1,
#     addmm for batches), best of 1 and 2 threads, with csipos's allocator policy;
#   - the limit of a batch-1 call: the four networks' weight bytes at the read bandwidth on a
#     buffer of that size (bench_nn bm_read_rate, same run); of a batched call: their FLOPs at
#     the sgemm rate on the widest layer's shape (bm_sgemm_rate) - features and fusion left out.
# Prints a markdown section (bench/run_all.sh collects it into bench/results.md).
#   bash bench/run_locate_bench.sh [BUILD_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
runs=${RUNS:-5}
csipos=$build/apps/csipos/csipos
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export MALLOC_MMAP_THRESHOLD_=268435456 MALLOC_TRIM_THRESHOLD_=536870912
peer_env=(env GLIBC_TUNABLES=glibc.malloc.hugetlb=1)
"$csipos" simulate --scenario livingroom-multipoint --out "$work/mp" --train 600 --test 1100 > "$work/setup.log" 2>&1 \
  || { cat "$work/setup.log" >&2; exit 1; }
models=()
for b in 0 1; do
  for m in 0 1; do
    # Timing only: one epoch is enough to give the networks real shapes and BatchNorm statistics.
    "$csipos" train --train "$work/mp/train.h5" --out "$work/n$b$m.ckpt" --ap $b --tx $m --compact \
      --epochs 1 --quiet >/dev/null 2>&1
    models+=(--model "$work/n$b$m.ckpt")
  done
done
# The peer computes the features csipos's networks take: checked on AP 0 before timing.
"$csipos" features --in "$work/mp/test.h5" --out "$work/f0.h5" --ap 0 --type autocorr-freq --compact --per-tx >/dev/null 2>&1
(cd "$here/peers" && "${peer_env[@]}" /usr/bin/python3 locate_peer.py --data "$work/mp/test.h5" --check "$work/f0.h5") >&2
"$build/bench/bench_nn" --benchmark_filter='bm_read_rate/(17|33|256)/|bm_sgemm_rate' --benchmark_repetitions=3 \
  --benchmark_report_aggregates_only=true --benchmark_format=json > "$work/read.json" 2> "$work/read.err" \
  || { cat "$work/read.err" >&2; exit 1; }
for ((i = 0; i < runs; i++)); do
  for t in 1 2; do
    for p in f32 f16; do
      "$build/bench/bench_locate" --data "$work/mp/test.h5" "${models[@]}" --precision $p --threads $t >> "$work/csipos.jsonl"
    done
    (cd "$here/peers" && "${peer_env[@]}" /usr/bin/python3 locate_peer.py --data "$work/mp/test.h5" --threads $t) >> "$work/peer.jsonl"
  done
done
/usr/bin/python3 - "$work" "$runs" <<'PY'
import json, statistics, sys
work, runs = sys.argv[1], int(sys.argv[2])
rows = [json.loads(l) for l in open(f"{work}/csipos.jsonl")]
peer = [json.loads(l) for l in open(f"{work}/peer.jsonl")]
med = lambda xs, k: statistics.median(x[k] for x in xs)

def best(xs, key, lower):  # (value, threads) of the better thread count's median
    by = {t: med([x for x in xs if x["threads"] == t], key) for t in sorted({x["threads"] for x in xs})}
    t = (min if lower else max)(by, key=by.get)
    return by[t], t

rates = json.load(open(f"{work}/read.json"))["benchmarks"]
read = {b["run_name"].replace("/repeats:5", ""): b["GB/s"] for b in rates
        if b.get("aggregate_name") == "median" and "GB/s" in b}
sgemm = max(b["GFLOP/s"] for b in rates if b.get("aggregate_name") == "median" and "GFLOP/s" in b) * 1e9
f = peer[0]["features_per_net"]
widths = [f, 1024, 512, 512, 256, 256, 484]
params = peer[0]["networks"] * sum(a * b + b for a, b in zip(widths, widths[1:]))

def read_rate(mib):  # GB/s on the nearest measured buffer size at or above mib, best of 1 and 2 threads
    sizes = sorted({int(k.split("/")[1]) for k in read})
    s = next((x for x in sizes if x >= mib), sizes[-1])
    return max(read[f"bm_read_rate/{s}/{t}/real_time"] for t in (1, 2)), s

pl, plt = best(peer, "latency_median_us", True)
pp = med([x for x in peer if x["threads"] == plt], "latency_p99_us")
pr, prt = best(peer, "positions_per_s", False)
print(f"## Deployed chain end to end: CSI of 2 APs -> features -> 4 networks -> Gaussian conflation (medians of {runs})\n")
batched_limit = sgemm / (2 * params)
sizes_used = []
print("| | batch-1 median, us | batch-1 p99, us | batched (1,024), positions/s | batch-1 speed-up | batched speed-up | batch-1 limit, us | batch-1 share of the limit | batched share of its limit |")
print("|---|---|---|---|---|---|---|---|---|")
for p, nbytes in (("f32", 4), ("f16", 2)):
    r = [x for x in rows if x["precision"] == p]
    l, lt = best(r, "latency_median_us", True)
    q = med([x for x in r if x["threads"] == lt], "latency_p99_us")
    t, tt = best(r, "positions_per_s", False)
    rate, size = read_rate(params * nbytes / 2**20)
    sizes_used.append(size)
    limit = params * nbytes / (rate * 1e9) * 1e6
    print(f"| csipos, {p} weights | {l:.0f} ({lt} thr) | {q:.0f} | {t:,.0f} ({tt} thr) | {pl / l:.2f}x | {t / pr:.2f}x | "
          f"{limit:.0f} | {100 * limit / l:.0f} % | {100 * t / batched_limit:.0f} % |")
f32_limit = params * 4 / (read_rate(params * 4 / 2**20)[0] * 1e9) * 1e6
print(f"| fair peer, f32 | {pl:.0f} ({plt} thr, {peer[0]['batch1_form']}) | {pp:.0f} | {pr:,.0f} ({prt} thr) | | | {f32_limit:.0f} | "
      f"{100 * f32_limit / pl:.0f} % | {100 * pr / batched_limit:.0f} % |")
print(f"\n{peer[0]['networks']} networks of {params / 1e6:.2f} M parameters in all ({f} compact features each); the batch-1 limit "
      f"is their bytes at the read bandwidth measured in the same run on a buffer of at least that size ("
      f"{' and '.join(str(x) for x in sizes_used)} MiB; bench_nn bm_read_rate, best of 1 and 2 threads): a call streams every weight once, so nothing can be faster. The batched "
      f"limit is {batched_limit:,.0f} positions/s: 2 FLOPs per weight at the sgemm rate on the widest layer's shape "
      f"({sgemm / 1e9:.0f} GFLOP/s, best of 1 and 2 threads, same run). The weights "
      "stay in cache between calls (the loop repeats the same 512 rows), as they would on an AP that serves one stream. "
      "The f16 row compares csipos's half-precision weights with the peer's float32; like for like is the f32 row. "
      "The peer's batch 1 is the faster of one addmv per layer and network and the four networks stacked as one "
      f"baddbmm per layer (medians {peer[0]['batch1_per_net_median_us']:.0f} and {peer[0]['batch1_stacked_median_us']:.0f} us in its first run).")
PY
