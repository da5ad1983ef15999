#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The probability-map network (F = 4096 features, K = 484 outputs, default widths), csipos next to
# the fair PyTorch peer (bench/peers/nn_peer.py) in the same session, medians of RUNS runs:
#   - training samples/s (batch 128, AdamW, stable BCE): both sides run the same LibTorch and
#     OpenBLAS, the peer with csipos's allocator policy and huge-page heap;
#   - batch-1 latency of the folded inference form (nn/dense_network.h, f32 and f16 weights)
#     against the peer's folded BatchNorm + torch.addmv in float32, with the weights warm (the same
#     pass again and again) and cold (a 256 MiB buffer read before each pass: from DRAM);
#   - the limit of a batch-1 pass: its weight bytes at the read bandwidth this machine reaches on
#     a buffer of the weights' size (warm) and of 256 MiB (DRAM), measured in the same run.
# Prints a markdown section (bench/run_all.sh collects it into bench/results.md).
#   bash bench/run_nn_bench.sh [BUILD_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
runs=${RUNS:-3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# The peer gets csipos's heap: csipos sets it with mallopt and madvise (core/heap_policy.h).
peer_env=(env MALLOC_MMAP_THRESHOLD_=268435456 MALLOC_TRIM_THRESHOLD_=536870912 GLIBC_TUNABLES=glibc.malloc.hugetlb=1)
filter='bm_train_step/2|bm_dense_predict/1/4096/|bm_dense_predict_cold/4096/|bm_read_rate/(11|21|256)/'
for ((i = 0; i < runs; i++)); do
  "$build/bench/bench_nn" --benchmark_filter="$filter" --benchmark_format=json 2> "$work/err" > "$work/c$i.json" \
    || { cat "$work/err" >&2; exit 1; }
  for t in 1 2; do "${peer_env[@]}" /usr/bin/python3 "$here/peers/nn_peer.py" --features 4096 --batch 128 --threads "$t" >> "$work/peer.jsonl"; done
done
/usr/bin/python3 - "$work" "$runs" <<'PY'
import glob, json, statistics, sys
work, runs = sys.argv[1], int(sys.argv[2])
rows = {}
for f in glob.glob(f"{work}/c*.json"):
    for b in json.load(open(f))["benchmarks"]:
        if b.get("run_type") == "aggregate":
            continue
        rows.setdefault(b["name"].replace("/repeats:5", "").replace("/iterations:300", ""), []).append(b)
med = lambda name, key: statistics.median(b[key] for b in rows[name])
best = lambda name, key: max(b[key] for b in rows[name])
peer = [json.loads(l) for l in open(f"{work}/peer.jsonl")]
pm = lambda t, key: statistics.median(p[key] for p in peer if p["threads"] == t)

def peer_best(key, lower_is_better):
    vals = {t: pm(t, key) for t in (1, 2)}
    t = min(vals, key=vals.get) if lower_is_better else max(vals, key=vals.get)
    return vals[t], t

print(f"## Probability-map network (F = 4096, K = 484, default widths; medians of {runs})\n")
train = med("bm_train_step/2/real_time", "items_per_second")
ptrain, pt = peer_best("train_samples_per_s", False)
print("| step | csipos | fair peer (best of 1, 2 thr) | csipos speed-up | limit | csipos / limit |\n|---|---|---|---|---|---|")
print(f"| training, samples/s (batch 128, AdamW, 2 thr) | {train:,.0f} | {ptrain:,.0f} ({pt} thr) | {train / ptrain:.2f}x | | |")
mb = {p: med(f"bm_dense_predict_cold/4096/2/{p}/manual_time", "weight_MB") for p in (0, 1)}
# Read bandwidth on the weights' own size (warm) and on 256 MiB (DRAM), best of 1 and 2 threads.
warm_rate = {0: max(best(f"bm_read_rate/21/{t}/real_time", "GB/s") for t in (1, 2)),
             1: max(best(f"bm_read_rate/11/{t}/real_time", "GB/s") for t in (1, 2))}
dram_rate = max(best(f"bm_read_rate/256/{t}/real_time", "GB/s") for t in (1, 2))
pw, pwt = peer_best("folded_batch1_warm_us", True)
pc, pct = peer_best("folded_batch1_cold_us", True)
for label, p in [("f32 weights", 0), ("f16 weights", 1)]:
    c_warm = min(med(f"bm_dense_predict/1/4096/{t}/{p}/real_time", "real_time") for t in (1, 2))
    c_cold = min(med(f"bm_dense_predict_cold/4096/{t}/{p}/manual_time", "real_time") for t in (1, 2))
    lim_warm = mb[p] * 1e6 / (warm_rate[p] * 1e9) * 1e6
    lim_cold = mb[p] * 1e6 / (dram_rate * 1e9) * 1e6
    print(f"| batch 1, weights warm, {label} ({mb[p]:.1f} MB), us | {c_warm:.0f} | {pw:.0f} (f32, {pwt} thr) | {pw / c_warm:.2f}x | "
          f"{lim_warm:.0f} | {100 * lim_warm / c_warm:.0f} % |")
    print(f"| batch 1, weights from DRAM, {label}, us | {c_cold:.0f} | {pc:.0f} (f32, {pct} thr) | {pc / c_cold:.2f}x | "
          f"{lim_cold:.0f} | {100 * lim_cold / c_cold:.0f} % |")
print(f"\nRead bandwidth measured in the same run (bench_nn bm_read_rate, best of 1 and 2 threads): "
      f"{warm_rate[0]:.0f} GB/s on 21 MiB, {warm_rate[1]:.0f} GB/s on 11 MiB, {dram_rate:.0f} GB/s on 256 MiB. "
      "The limit of a batch-1 pass is its weight bytes at that rate; csipos's batch-1 figures are its best of 1 and 2 threads, "
      "each the mean over Google Benchmark's iterations (the peer's: the median of its passes). "
      "The f16 rows compare csipos's half-precision weights with the peer's float32: like for like is the f32 row. "
      "Both sides run training on the same LibTorch and OpenBLAS, so its ratio measures csipos's loop around them.")
PY
