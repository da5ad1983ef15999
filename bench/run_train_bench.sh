#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Accuracy and training time on simulated lab-los (16,000 training / 2,000 VIP test rows), medians
# of RUNS runs (default 3):
#   - `csipos train` with its defaults (compact autocorr-freq features of both TX antennas, AdamW
#     batch 128, lr 1e-3 with cosine decay to 2 %, every row, 30 epochs, 2 threads), timed
#     process start to exit (reading the dataset and computing the features included);
#   - the straightforward PyTorch pipeline on the same features (bench/peers/train_peer.py: the
#     same network and loss, Glorot, Adam 1e-3 with the same cosine decay, batch 128, every row,
#     30 epochs, 2 threads, csipos's allocator policy), timed process start to exit (interpreter,
#     imports and reading csipos's feature files included; computing them not) and its epoch loop
#     (csipos's own, from its report), next to the loop's limit (GEMM FLOPs at the sgemm rate).
# Prints a markdown section (bench/run_all.sh collects it into bench/results.md).
#   bash bench/run_train_bench.sh [BUILD_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
runs=${RUNS:-3}
csipos=$build/apps/csipos/csipos
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
peer_env=(env MALLOC_MMAP_THRESHOLD_=268435456 MALLOC_TRIM_THRESHOLD_=536870912 GLIBC_TUNABLES=glibc.malloc.hugetlb=1)
setup() { "$@" > "$work/setup.log" 2>&1 || { cat "$work/setup.log" >&2; exit 1; }; }
setup "$csipos" simulate --scenario lab-los --out "$work/lab"
setup "$csipos" features --in "$work/lab/train.h5" --out "$work/ftr.h5" --type autocorr-freq --compact
setup "$csipos" features --in "$work/lab/test.h5" --out "$work/fte.h5" --type autocorr-freq --compact
# The limit: a run's GEMM FLOPs at the sgemm rate on the widest layer's shape, same run.
"$build/bench/bench_nn" --benchmark_filter='bm_sgemm_rate' --benchmark_repetitions=3 --benchmark_report_aggregates_only=true \
  --benchmark_format=json > "$work/sgemm.json" 2> "$work/sgemm.err" || { cat "$work/sgemm.err" >&2; exit 1; }
for ((i = 0; i < runs; i++)); do
  start=$(date +%s.%N)
  "$csipos" train --train "$work/lab/train.h5" --out "$work/m.ckpt" --threads 2 --quiet > "$work/train.txt" 2>&1 \
    || { cat "$work/train.txt" >&2; exit 1; }
  end=$(date +%s.%N)
  # Its own report: "trained P parameters on N rows (V for validation) in S s; ..."
  loop=$(sed -n 's/.* in \([0-9.]*\) s;.*/\1/p' "$work/train.txt" | tail -n 1)
  "$csipos" predict --model "$work/m.ckpt" --in "$work/lab/test.h5" --out "$work/p.h5" >/dev/null
  "$csipos" evaluate --pred "$work/p.h5" --truth "$work/lab/test.h5" --json "$work/e.json" >/dev/null
  /usr/bin/python3 -c "import json, sys; d = json.load(open(sys.argv[1])); d['process_s'] = float(sys.argv[3]) - float(sys.argv[2]); d['train_s'] = float(sys.argv[4]); print(json.dumps(d))" \
    "$work/e.json" "$start" "$end" "$loop" >> "$work/c.jsonl"
  start=$(date +%s.%N)
  "${peer_env[@]}" /usr/bin/python3 "$here/peers/train_peer.py" --train-features "$work/ftr.h5" --test-features "$work/fte.h5" \
    --dataset "$work/lab/train.h5" --epochs 30 --schedule cosine --lr-floor 0.02 --init glorot --threads 2 > "$work/p.json"
  end=$(date +%s.%N)
  /usr/bin/python3 -c "import json, sys; d = json.load(open(sys.argv[1])); d['process_s'] = float(sys.argv[3]) - float(sys.argv[2]); print(json.dumps(d))" \
    "$work/p.json" "$start" "$end" >> "$work/p.jsonl"
done
/usr/bin/python3 - "$work" <<'PY'
import json, statistics as st, sys
import h5py
w = sys.argv[1]
c = [json.loads(l) for l in open(f"{w}/c.jsonl")]
p = [json.loads(l) for l in open(f"{w}/p.jsonl")]
med = lambda rows, k: st.median(r[k] for r in rows)
sgemm = max(b["GFLOP/s"] for b in json.load(open(f"{w}/sgemm.json"))["benchmarks"] if b.get("aggregate_name") == "median") * 1e9
with h5py.File(f"{w}/ftr.h5") as f:
    rows, features = f["features"].shape[0], f["features"].shape[-1]
widths = [features, 1024, 512, 512, 256, 256, 484]
params = sum(a * b for a, b in zip(widths, widths[1:]))
epochs = 30
limit = 6 * params * (rows // 128 * 128) * epochs / sgemm   # forward 2, backward 4 FLOPs per weight and row
print(f"## A whole training run: lab-los, {rows:,} rows, {epochs} epochs, compact autocorr-freq features ({features}), 2 threads (medians of {len(c)})\n")
print("| | test mean | median | p95 | process start to exit | epoch loop | loop limit | loop share of the limit |")
print("|---|---|---|---|---|---|---|---|")
for name, r in (("`csipos train` (defaults)", c), ("PyTorch peer", p)):
    print(f"| {name} | {100 * med(r, 'mean_m'):.1f} cm | {100 * med(r, 'median_m'):.1f} cm | {100 * med(r, 'p95_m'):.1f} cm "
          f"| {med(r, 'process_s'):.1f} s | {med(r, 'train_s'):.1f} s | {limit:.1f} s | {100 * limit / med(r, 'train_s'):.0f} % |")
print(f"\ncsipos speed-up: {med(p, 'train_s') / med(c, 'train_s'):.2f}x on the epoch loop (like for like), "
      f"{med(p, 'process_s') / med(c, 'process_s'):.2f}x process start to exit (csipos's includes reading the dataset and "
      "computing the features; the peer reads csipos's feature files). Both run the same LibTorch and OpenBLAS for the "
      f"network. The limit: 6 FLOPs per weight and training row (forward 2, backward 4) at the sgemm rate ({sgemm / 1e9:.0f} "
      "GFLOP/s on the widest layer's shape, best of 1 and 2 threads, same run); the optimiser, loss and BatchNorm are "
      "left out. The peer runs on 2 threads only (a training run on 1 thread takes about twice as long on either side; "
      "the network's table compares the step on both).")
PY
