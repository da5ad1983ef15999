#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The probability-map network: training samples/s, batch-1 latency and batch-1024 throughput of
# csipos (LibTorch for training and the Torch path; the folded f32/f16 inference form) next to
# the same network, batch and thread count in PyTorch (bench/peers/nn_peer.py), same session,
# medians of RUNS runs, for full (4096) and compact (2048) feature vectors.
#   bash bench/run_nn_bench.sh [BUILD_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
runs=${RUNS:-3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for ((i = 0; i < runs; i++)); do
  "$build/bench/bench_nn" --benchmark_format=json 2>/dev/null > "$work/c$i.json"
  for f in 4096 2048; do
    /usr/bin/python3 "$here/peers/nn_peer.py" --features $f --batch 128 --threads 2 | sed "s/^{/{\"features\": $f, /" >> "$work/peer.jsonl"
  done
done
/usr/bin/python3 - "$work" "$runs" <<'PY'
import glob, json, statistics, sys
work, runs = sys.argv[1], int(sys.argv[2])
rows = {}
for f in glob.glob(f"{work}/c*.json"):
    for b in json.load(open(f))["benchmarks"]:
        rows.setdefault(b["name"], []).append(b)
med = lambda name, key: statistics.median(b[key] for b in rows[name])
peer = [json.loads(l) for l in open(f"{work}/peer.jsonl")]
pm = lambda f, key: statistics.median(p[key] for p in peer if p["features"] == f)
train = med("bm_train_step/2/real_time", "items_per_second")
print(f"probability-map network, default widths, K = 484, 2 threads; medians of {runs} runs")
print(f"training (F = 4096, batch 128, AdamW): csipos {train:,.0f} samples/s, PyTorch {pm(4096, 'train_samples_per_s'):,.0f} samples/s, "
      f"ratio {train / pm(4096, 'train_samples_per_s'):.2f}x")
print(f"{'batch-1 latency [us]':<34}{'F = 4096':>10}{'F = 2048':>10}")
for label, name in [("csipos, Torch path", "bm_predict/1/{f}/2/real_time"),
                    ("csipos, folded f32", "bm_dense_predict/1/{f}/2/0/real_time"),
                    ("csipos, folded f16 weights", "bm_dense_predict/1/{f}/2/1/real_time")]:
    vals = [med(name.format(f=f), "real_time") for f in (4096, 2048)]
    print(f"{label:<34}{vals[0]:>10.0f}{vals[1]:>10.0f}")
print(f"{'PyTorch peer':<34}{pm(4096, 'latency_batch1_median_us'):>10.0f}{pm(2048, 'latency_batch1_median_us'):>10.0f}")
for f in (4096, 2048):
    best = med(f"bm_dense_predict/1/{f}/2/1/real_time", "real_time")
    print(f"F = {f}: f16 folded batch-1 latency = {best / pm(f, 'latency_batch1_median_us'):.2f} x the peer's")
print(f"batch 1024: csipos Torch path {med('bm_predict/1024/4096/2/real_time', 'items_per_second'):,.0f} samples/s, "
      f"folded f32 (F = 2048) {med('bm_dense_predict/1024/2048/2/0/real_time', 'items_per_second'):,.0f}; "
      f"PyTorch {pm(4096, 'infer_batch1024_samples_per_s'):,.0f} (F = 4096), {pm(2048, 'infer_batch1024_samples_per_s'):,.0f} (F = 2048)")
PY
