#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Simulator throughput: csipos (end to end, 2 threads, HDF5 files included) next to the NumPy
# peer doing the same geometry -> rays -> frequency response -> impairments -> noise for the
# same scenario, run in the same session. Medians of RUNS runs.
#   bash bench/run_sim_bench.sh [BUILD_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
csipos=$build/apps/csipos/csipos
runs=${RUNS:-5}
scenario=${SCENARIO:-lab-los}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

"$csipos" simulate --scenario "$scenario" --dump-config > "$work/scenario.json"

median() { sort -g | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }

csipos_rates=() peer_rates=()
for ((i = 0; i < runs; i++)); do
  line=$("$csipos" simulate --scenario "$scenario" --out "$work/out" --train 8000 --test 2000 \
           --threads 2 --seed $((i + 1)) 2>/dev/null)
  csipos_rates+=("$(sed -E 's/.*\(([0-9.]+) rows\/s\).*/\1/' <<<"$line")")
  best=0
  for variant in "" "--single"; do
    r=$(/usr/bin/python3 "$here/peers/sim_peer.py" --scenario-json "$work/scenario.json" \
          --samples 1000 --seed $((i + 1)) $variant | sed -E 's/.*"samples_per_s": ([0-9.]+).*/\1/')
    best=$(awk -v a="$best" -v b="$r" 'BEGIN {print (b > a ? b : a)}')
  done
  peer_rates+=("$best")
done
c=$(printf '%s\n' "${csipos_rates[@]}" | median)
p=$(printf '%s\n' "${peer_rates[@]}" | median)
printf 'simulator throughput, scenario %s, 4x2 link, W = 256, %d runs (medians)\n' "$scenario" "$runs"
printf '  csipos simulate (2 threads, writes HDF5): %8.0f samples/s   runs: %s\n' "$c" "${csipos_rates[*]}"
printf '  NumPy peer (best of float64/complex64):   %8.0f samples/s   runs: %s\n' "$p" "${peer_rates[*]}"
printf '  ratio csipos / peer:                      %8.1fx\n' "$(awk -v a="$c" -v b="$p" 'BEGIN {print a / b}')"
echo
"$build/bench/bench_sim" --benchmark_repetitions="$runs" --benchmark_report_aggregates_only=true \
  2>/dev/null | grep -E "median|Benchmark|---"
