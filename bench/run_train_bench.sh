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
#     imports and reading csipos's feature files included; computing them not) and its epoch loop.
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
"$csipos" simulate --scenario lab-los --out "$work/lab" >/dev/null 2>&1
"$csipos" features --in "$work/lab/train.h5" --out "$work/ftr.h5" --type autocorr-freq --compact >/dev/null 2>&1
"$csipos" features --in "$work/lab/test.h5" --out "$work/fte.h5" --type autocorr-freq --compact >/dev/null 2>&1
for ((i = 0; i < runs; i++)); do
  start=$(date +%s.%N)
  "$csipos" train --train "$work/lab/train.h5" --out "$work/m.ckpt" --threads 2 --quiet > "$work/train.txt" 2>&1
  end=$(date +%s.%N)
  "$csipos" predict --model "$work/m.ckpt" --in "$work/lab/test.h5" --out "$work/p.h5" >/dev/null
  "$csipos" evaluate --pred "$work/p.h5" --truth "$work/lab/test.h5" --json "$work/e.json" >/dev/null
  /usr/bin/python3 -c "import json, sys; d = json.load(open(sys.argv[1])); d['process_s'] = float(sys.argv[3]) - float(sys.argv[2]); print(json.dumps(d))" \
    "$work/e.json" "$start" "$end" >> "$work/c.jsonl"
  start=$(date +%s.%N)
  "${peer_env[@]}" /usr/bin/python3 "$here/peers/train_peer.py" --train-features "$work/ftr.h5" --test-features "$work/fte.h5" \
    --dataset "$work/lab/train.h5" --epochs 30 --schedule cosine --lr-floor 0.02 --init glorot --threads 2 > "$work/p.json"
  end=$(date +%s.%N)
  /usr/bin/python3 -c "import json, sys; d = json.load(open(sys.argv[1])); d['process_s'] = float(sys.argv[3]) - float(sys.argv[2]); print(json.dumps(d))" \
    "$work/p.json" "$start" "$end" >> "$work/p.jsonl"
done
/usr/bin/python3 - "$work" <<'PY'
import json, statistics as st, sys
w = sys.argv[1]
c = [json.loads(l) for l in open(f"{w}/c.jsonl")]
p = [json.loads(l) for l in open(f"{w}/p.jsonl")]
med = lambda rows, k: st.median(r[k] for r in rows)
print(f"## A whole training run: lab-los, 16,000 rows, 30 epochs, compact autocorr-freq features, 2 threads (medians of {len(c)})\n")
print("| | test mean | median | p95 | process start to exit | epoch loop |\n|---|---|---|---|---|---|")
for name, rows in (("`csipos train` (defaults)", c), ("PyTorch peer", p)):
    loop = f"{med(rows, 'train_s'):.1f} s" if "train_s" in rows[0] else ""
    print(f"| {name} | {100 * med(rows, 'mean_m'):.1f} cm | {100 * med(rows, 'median_m'):.1f} cm | {100 * med(rows, 'p95_m'):.1f} cm "
          f"| {med(rows, 'process_s'):.1f} s | {loop} |")
print(f"\ncsipos's run takes {med(c, 'process_s') / med(p, 'process_s'):.2f}x the peer's process time; csipos's includes "
      "reading the dataset and computing the features, the peer reads csipos's feature files. Both run the same "
      "LibTorch and OpenBLAS for the network, so the time measures the loop around them; the training step alone is "
      "in the network's table. No limit is given: a run's time is that of its GEMMs, compared in the network's table.")
PY
