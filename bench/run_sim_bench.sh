#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Simulator throughput, medians of RUNS runs, printed as a markdown section:
#   - end to end: `csipos simulate` (2 threads, HDF5 files written) next to the fair NumPy peer
#     (bench/peers/sim_peer.py: the same geometry -> rays -> frequency response -> impairments ->
#     noise, its best of the direct, complex64 and factorised syntheses on 1 and 2 threads, with
#     csipos's allocator policy; it writes no file);
#   - the synthesis kernel (bench_sim, one thread) next to its limit: 8 real FLOPs per ray, tone
#     and antenna pair at the cgemm rate this machine reaches on one thread (bench_features).
#   bash bench/run_sim_bench.sh [BUILD_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
csipos=$build/apps/csipos/csipos
runs=${RUNS:-5}
scenario=${SCENARIO:-lab-los}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export MALLOC_MMAP_THRESHOLD_=268435456 MALLOC_TRIM_THRESHOLD_=536870912
# And the peers' heap in transparent huge pages, as csipos marks its own (core/heap_policy.cpp):
# a fresh 4 MB buffer then costs 2 page faults instead of 1,024. Only the peers get it: csipos
# runs as a user runs it.
peer_env=(env GLIBC_TUNABLES=glibc.malloc.hugetlb=1)

"$csipos" simulate --scenario "$scenario" --dump-config > "$work/scenario.json"
/usr/bin/python3 "$here/peers/sim_peer.py" --check > /dev/null
for ((i = 0; i < runs; i++)); do
  "$csipos" simulate --scenario "$scenario" --out "$work/out" --train 8000 --test 2000 --threads 2 --seed $((i + 1)) \
    2>/dev/null | sed -E 's/.*\(([0-9.]+) rows\/s\).*/{"csipos": \1}/' >> "$work/runs.jsonl"
  for variant in direct single factorised; do
    for t in 1 2; do
      samples=1000
      [[ $variant == factorised ]] || samples=200  # the slow forms: ~60 packets/s
      "${peer_env[@]}" /usr/bin/python3 "$here/peers/sim_peer.py" --scenario-json "$work/scenario.json" --samples "$samples" --seed $((i + 1)) \
        --variant "$variant" --threads "$t" >> "$work/runs.jsonl"
    done
  done
done
"$build/bench/bench_sim" --benchmark_repetitions="$runs" --benchmark_report_aggregates_only=true \
  --benchmark_format=json > "$work/sim.json" 2> "$work/bench.err" || { cat "$work/bench.err" >&2; exit 1; }
"$build/bench/bench_features" --benchmark_filter='bm_cgemm_rate' --benchmark_repetitions="$runs" \
  --benchmark_report_aggregates_only=true --benchmark_format=json > "$work/gemm.json" 2> "$work/bench.err" || { cat "$work/bench.err" >&2; exit 1; }

PYTHONPATH="$here" /usr/bin/python3 - "$work" "$runs" "$scenario" <<'PY'
import json, statistics, sys
from feature_limits import medians_by_name
work, runs, scenario = sys.argv[1], sys.argv[2], sys.argv[3]
csipos, peer = [], {}
for line in open(f"{work}/runs.jsonl"):
    r = json.loads(line)
    if "csipos" in r:
        csipos.append(r["csipos"])
    else:
        peer.setdefault((r["variant"], r["threads"]), []).append(r["samples_per_s"])
c = statistics.median(csipos)
best = max(peer, key=lambda k: statistics.median(peer[k]))
p = statistics.median(peer[best])
sim = medians_by_name(json.load(open(f"{work}/sim.json")))
gemm1 = medians_by_name(json.load(open(f"{work}/gemm.json")))["max"]["bm_cgemm_rate/1/real_time"]["GFLOP/s"] * 1e9  # the best rate seen
rays = sim["bm_rays"]["rays"]
synth = sim["bm_synthesize"]["items_per_second"]
limit = gemm1 / (8 * rays * 242 * 8)      # 8 antenna pairs x rays x 242 tones, 8 FLOPs per complex multiply-add
print(f"## Simulator, scenario {scenario} (4 x 2 link, W = 256; medians of {runs})\n")
print("| step | csipos | fair peer | ratio | limit | csipos / limit |\n|---|---|---|---|---|---|")
print(f"| `simulate` end to end, packets/s (csipos 2 threads, writes HDF5) | {c:,.0f} | {p:,.0f} ({best[0]}, {best[1]} thr) | "
      f"{c / p:.1f}x | | |")
print(f"| frequency response of one packet, packets/s on 1 thread ({rays:.0f} rays) | {synth:,.0f} | | | {limit:,.0f} | "
      f"{100 * synth / limit:.0f} % |")
print("\nThe peer's variants (packets/s, median): " + ", ".join(
    f"{v} {t} thr {statistics.median(r):,.0f}" for (v, t), r in sorted(peer.items())) + ".")
print(f"The synthesis limit: 8 real FLOPs per (ray, tone, antenna pair) at the one-thread cgemm rate "
      f"({gemm1 / 1e9:.0f} GFLOP/s, bench_features, same run). The peer writes no file; csipos writes two.")
PY
