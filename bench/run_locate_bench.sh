#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# End-to-end inference, CSI -> features -> 4 networks -> Gaussian conflation -> position, on the
# two-AP living room (2 APs x 2 TX antennas = 4 per-(AP, TX) networks, default widths, compact
# offset-invariant features): csipos (bench_locate, f32 and f16 weights) next to the NumPy +
# PyTorch peer (bench/peers/locate_peer.py), same session, medians of RUNS runs.
#   bash bench/run_locate_bench.sh [BUILD_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
runs=${RUNS:-5}
csipos=$build/apps/csipos/csipos
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$csipos" simulate --scenario livingroom-multipoint --out "$work/mp" --train 600 --test 1100 >/dev/null 2>&1
models=()
for b in 0 1; do
  for m in 0 1; do
    # Timing only: one epoch is enough to give the networks real shapes and BatchNorm statistics.
    "$csipos" train --train "$work/mp/train.h5" --out "$work/n$b$m.ckpt" --ap $b --tx $m --compact \
      --epochs 1 --quiet >/dev/null 2>&1
    models+=(--model "$work/n$b$m.ckpt")
  done
done
for ((i = 0; i < runs; i++)); do
  for p in f32 f16; do
    "$build/bench/bench_locate" --data "$work/mp/test.h5" "${models[@]}" --precision $p >> "$work/csipos.jsonl"
  done
  (cd "$here/peers" && /usr/bin/python3 locate_peer.py --data "$work/mp/test.h5") >> "$work/peer.jsonl"
done
/usr/bin/python3 - "$work/csipos.jsonl" "$work/peer.jsonl" <<'PY'
import json, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
peer = [json.loads(l) for l in open(sys.argv[2])]
med = lambda xs, k: statistics.median(x[k] for x in xs)
pl, pp, pr = med(peer, "latency_median_us"), med(peer, "latency_p99_us"), med(peer, "positions_per_s")
print(f"end-to-end inference, 4 networks + Gaussian conflation, 2 threads; medians of {len(peer)} runs")
print(f"{'':<22}{'batch-1 median':>16}{'batch-1 p99':>14}{'batched':>16}{'batch-1 vs peer':>17}")
for p in ["f32", "f16"]:
    r = [x for x in rows if x["precision"] == p]
    l, q, t = med(r, "latency_median_us"), med(r, "latency_p99_us"), med(r, "positions_per_s")
    print(f"{'csipos, ' + p + ' weights':<22}{l:>13.0f} us{q:>11.0f} us{t:>11.0f} pos/s{pl / l:>16.1f}x")
print(f"{'NumPy + PyTorch peer':<22}{pl:>13.0f} us{pp:>11.0f} us{pr:>11.0f} pos/s")
PY
