#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Capture parse throughput (4366c0 Nexmon fixture): csipos (bench_parse) next to the Python
# struct/NumPy peer (bench/peers/parse_peer.py), same session, medians of RUNS runs.
#   bash bench/run_parse_bench.sh [BUILD_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
runs=${RUNS:-5}
pcap=$here/../../shared/fixtures/nexmon/example_4366c0.pcap
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for ((i = 0; i < runs; i++)); do
  "$build/bench/bench_parse" --benchmark_filter=bm_nexmon --benchmark_format=json 2>/dev/null \
    | /usr/bin/python3 -c "import json,sys; print(json.load(sys.stdin)['benchmarks'][0]['items_per_second'])" >> "$work/c.txt"
  /usr/bin/python3 "$here/peers/parse_peer.py" --pcap "$pcap" >> "$work/p.jsonl"
done
/usr/bin/python3 - "$work/c.txt" "$work/p.jsonl" <<'PY'
import json, statistics, sys
c = statistics.median(float(l) for l in open(sys.argv[1]))
p = statistics.median(json.loads(l)["packets_per_s"] for l in open(sys.argv[2]))
print(f"Nexmon 4366c0 parse + group, medians of 5 runs: csipos {c:,.0f} packets/s, Python peer {p:,.0f} packets/s, ratio {c / p:.1f}x")
PY
