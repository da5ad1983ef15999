#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Accuracy and training time on simulated lab-los (16,000 training / 2,000 VIP test rows, compact
# offset-invariant features, 30 epochs, default widths, 2 threads): `csipos train` with its
# default recipe next to the straightforward PyTorch pipeline (bench/peers/train_peer.py: fixed
# learning rate 1e-3, batch 128, no validation split), same features, same session.
#   bash bench/run_train_bench.sh [BUILD_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
csipos=$build/apps/csipos/csipos
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$csipos" simulate --scenario lab-los --out "$work/lab" >/dev/null 2>&1
"$csipos" features --in "$work/lab/train.h5" --out "$work/ftr.h5" --type autocorr-freq --compact >/dev/null 2>&1
"$csipos" features --in "$work/lab/test.h5" --out "$work/fte.h5" --type autocorr-freq --compact >/dev/null 2>&1
start=$(date +%s.%N)
"$csipos" train --train "$work/lab/train.h5" --out "$work/m.ckpt" --compact --epochs 30 --quiet > "$work/train.txt" 2>&1
end=$(date +%s.%N)
"$csipos" predict --model "$work/m.ckpt" --in "$work/lab/test.h5" --out "$work/p.h5" >/dev/null
"$csipos" evaluate --pred "$work/p.h5" --truth "$work/lab/test.h5" --json "$work/e.json" >/dev/null
/usr/bin/python3 "$here/peers/train_peer.py" --train-features "$work/ftr.h5" --test-features "$work/fte.h5" \
  --dataset "$work/lab/train.h5" --epochs 30 > "$work/peer.json"
/usr/bin/python3 - "$work" "$start" "$end" <<'PY'
import json, sys
w, t0, t1 = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
c, p = json.load(open(f"{w}/e.json")), json.load(open(f"{w}/peer.json"))
print("lab-los, 16,000 training rows, 30 epochs, compact autocorr-freq features, 2 threads")
print(f"{'':<26}{'mean':>8}{'median':>8}{'p95':>8}  {'training':>10}")
print(f"{'csipos train':<26}{100 * c['mean_m']:>6.1f}cm{100 * c['median_m']:>6.1f}cm{100 * c['p95_m']:>6.1f}cm  {t1 - t0:>8.1f} s")
print(f"{'PyTorch peer':<26}{100 * p['mean_m']:>6.1f}cm{100 * p['median_m']:>6.1f}cm{100 * p['p95_m']:>6.1f}cm  {p['train_s']:>8.1f} s")
print(f"(csipos's time includes reading the dataset and computing features; the peer's is its epoch loop only)")
PY
