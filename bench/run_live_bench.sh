#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The live central processor's throughput, all on one broker in one run: N packets of
# ten devices heard by 4 APs (4 N reports, 2 TX antennas each, QoS 1) published by
# bench_live_publish (libmosquitto) as fast as the broker takes them, received by
#   (a) mosquitto_sub, a do-nothing C subscriber: the broker's loopback limit;
#   (b) `csipos fusion-service --no-track` (Gaussian conflation);
#   (c) the paho-mqtt + NumPy peer (bench/peers/fusion_peer.py, the same fusion).
# Medians of RUNS runs (default 3). Prints a markdown section.
# Each receiver drains a queue the broker holds for it (see below).
#   bash bench/run_live_bench.sh [BUILD_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
runs=${RUNS:-3}
packets=${PACKETS:-10000}
csipos=$build/apps/csipos/csipos
for tool in mosquitto mosquitto_sub; do
  command -v "$tool" >/dev/null || { echo "run_live_bench.sh: '$tool' is not installed (scripts/setup.sh installs mosquitto)" >&2; exit 1; }
done
work=$(mktemp -d)
broker=
cleanup() { [[ -n $broker ]] && kill "$broker" 2>/dev/null; wait 2>/dev/null || true; rm -rf "$work"; }
trap cleanup EXIT
source "$here/../tests/integration/mosquitto_support.sh"
start_mosquitto "$work" "allow_anonymous true" "max_queued_messages 0"
PYTHONPATH="$here/../tests/integration" /usr/bin/python3 - "$work/messages" "$packets" <<'PY'
import struct, sys
import numpy as np
from live_reports import encode_report
out, n = sys.argv[1], int(sys.argv[2])
rng = np.random.default_rng(1)
# Ten devices, their packets interleaved: fewer than 4,096 per device, so no sequence number
# comes back while the queue drains (a device at 1,000 packets/s wraps every 4 s).
devices = [f"02:00:00:00:00:{d:02x}" for d in range(10)]
with open(out, "wb") as f:
    for p in range(n // len(devices)):
        for device in devices:
            for ap in ("AP1", "AP2", "AP3", "AP4"):
                est = [(m, rng.uniform(0, 5, 2), np.diag(rng.uniform(0.01, 0.2, 2))) for m in range(2)]
                payload = encode_report("bench", ap, device, 1e9 + 0.001 * p, p, 1, est)
                topic = f"csipos/v1/bench/reports/{ap}/{device}".encode()
                f.write(struct.pack("<H", len(topic)) + topic + struct.pack("<I", len(payload)) + payload)
PY
reports=$((4 * packets))
publish() { "$build/bench/bench_live_publish" --port "$port" --messages "$work/messages" --client-id "pub-$1-$i"; }
wait_for() { for ((k = 0; k < 100; k++)); do grep -q "$1" "$2" && return 0; sleep 0.1; done; cat "$2" >&2; return 1; }
# Each receiver drains a full queue: it subscribes once (a persistent session), goes away, the
# reports are published into the broker's queue for it, and it comes back. So the load is not
# the publisher's speed, and each rate is the receiver's (and the broker's delivery).
for ((i = 0; i < runs; i++)); do
  # (a) the broker's limit: a C subscriber that only counts, process start to exit.
  sub=(mosquitto_sub -V 5 -p "$port" -q 1 -c -i "sub-$i" -x 3600 -t 'csipos/v1/bench/reports/#')
  "${sub[@]}" -W 1 > /dev/null 2>&1 || true
  publish sub > /dev/null
  start=$(date +%s.%N)
  timeout 300 "${sub[@]}" -C "$reports" > /dev/null
  end=$(date +%s.%N)
  /usr/bin/python3 -c "import sys, json; print(json.dumps({'seconds': float(sys.argv[2]) - float(sys.argv[1])}))" "$start" "$end" >> "$work/limit.jsonl"
  # (b) csipos, with its own first-report-to-last-position time.
  svc=("$csipos" fusion-service --site bench --port "$port" --client-id "svc-$i" --no-track --aps AP1 AP2 AP3 AP4 --wait 1)
  "${svc[@]}" --idle-exit 0.3 2> /dev/null
  publish svc > /dev/null
  "${svc[@]}" --idle-exit 1 2> "$work/svc.txt"
  grep -q "$packets positions published" "$work/svc.txt" || { cat "$work/svc.txt" >&2; echo "not every packet fused" >&2; exit 1; }
  sed -n 's/.*first report to last position \([0-9.]*\) s: \([0-9]*\) reports\/s/{"seconds": \1, "reports_per_s": \2}/p' "$work/svc.txt" >> "$work/csipos.jsonl"
  # (c) the peer, the same way.
  peer=(/usr/bin/python3 "$here/peers/fusion_peer.py" --port "$port" --site bench --aps AP1 AP2 AP3 AP4 --client-id "peer-$i")
  "${peer[@]}" --idle-exit 0.3 --wait-first 0.3 > /dev/null
  publish peer > /dev/null
  "${peer[@]}" --idle-exit 1 | tail -n 1 >> "$work/peer.jsonl"
done
/usr/bin/python3 - "$work" "$reports" "$packets" <<'PY'
import json, statistics, sys
w, reports, packets = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
load = lambda f: [json.loads(l) for l in open(f"{w}/{f}") if l.strip()]
limit = reports / statistics.median(r["seconds"] for r in load("limit.jsonl"))
c = statistics.median(r["reports_per_s"] for r in load("csipos.jsonl"))
peer = load("peer.jsonl")
assert all(p["positions"] == packets for p in peer), peer
p = statistics.median(r["reports_per_s"] for r in peer)
print(f"## Live fusion service: {packets:,} packets of 10 devices x 4 APs = {reports:,} reports through one broker (medians of {len(peer)})\n")
print("| receiver | reports/s | csipos speed-up | share of the broker's limit |\n|---|---|---|---|")
print(f"| `csipos fusion-service` (Gaussian conflation, no tracking) | {c:,.0f} | {c / p:.1f}x | {100 * c / limit:.0f} % |")
print(f"| paho-mqtt + NumPy peer (same fusion) | {p:,.0f} | | {100 * p / limit:.0f} % |")
print(f"| `mosquitto_sub`, a do-nothing C subscriber: the broker's limit | {limit:,.0f} | | 100 % |")
print("\nEach receiver drains the same queue of QoS 1 reports the broker holds for its persistent session "
      "(published by bench_live_publish while it was away), so the rate is the receiver's and the broker's delivery, not "
      "the publisher's. csipos's and the peer's rates run from their first report to their last position (published "
      "QoS 1 to the same broker); the subscriber's is its process start to exit. Every receiver fused or counted every "
      "packet.")
PY
