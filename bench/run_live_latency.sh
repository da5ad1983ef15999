#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The live system's latency, UDP frame to published position (goal: p99 <= 5 ms at
# 1,000 packets/s per AP with four APs), everything on this machine's 2 cores at once: mosquitto,
# the `csipos agent`s (each its AP's two per-TX networks at the default size), `csipos
# fusion-service` (Gaussian conflation + tracking) and bench_live_latency, which sends every AP's
# frames of a packet in one burst and times the position's arrival. Configurations
# APS:RATE:THREADS[:HIDDEN[:PRECISION]] (CONFIGS; HIDDEN the five widths joined by '-', default
# csipos train's 1024-512-512-256-256; PRECISION f32 or f16, default f32): one agent alone (an
# AP's own host), four sharing the cores, at the default size and smaller. Beside them, the
# path's floor: the broker's own round trip, a publish to mosquitto and back to a subscriber on
# loopback. Medians of RUNS runs (default 3) of SECONDS_PER_RUN (default 10) each.
# Prints a markdown section.
#   bash bench/run_live_latency.sh [BUILD_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
runs=${RUNS:-3}
seconds=${SECONDS_PER_RUN:-10}
rate=${RATE:-1000}
default_hidden=1024-512-512-256-256
csipos=$build/apps/csipos/csipos
command -v mosquitto >/dev/null || { echo "run_live_latency.sh: mosquitto is not installed (scripts/setup.sh installs it)" >&2; exit 1; }
work=$(mktemp -d)
broker=
pids=()
source "$here/../tests/integration/mosquitto_support.sh"
trap stop_everything EXIT
py=/usr/bin/python3

# A four-AP room: livingroom-multipoint with two more APs on the other walls.
"$csipos" simulate --scenario livingroom-multipoint --dump-config > "$work/base.json"
$py - "$work/base.json" "$work/room.json" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
c["name"] = "livingroom-4ap"
ap = c["aps"][0]
c["aps"] += [dict(ap, name="AP3", position_m=[4.65, 3.25, 0.9]), dict(ap, name="AP4", position_m=[2.3, 0.35, 1.0], array_azimuth_rad=0.0)]
json.dump(c, open(sys.argv[2], "w"), indent=1)
PY
"$csipos" simulate --config "$work/room.json" --out "$work/room" --train 300 --test 200 > "$work/setup.log" 2>&1 \
  || { cat "$work/setup.log" >&2; exit 1; }
# Two per-TX networks per AP at the widths `hidden` (1024-512-...), trained once.
# Timing only: one epoch gives the networks their real shapes and BatchNorm statistics.
networks() {
  local hidden=$1 b m
  [[ -f $work/$hidden/n31.ckpt ]] && return
  mkdir -p "$work/$hidden"
  for b in 0 1 2 3; do
    for m in 0 1; do
      "$csipos" train --train "$work/room/train.h5" --out "$work/$hidden/n$b$m.ckpt" --ap $b --tx $m --epochs 1 --quiet \
        --hidden ${hidden//-/ } >/dev/null 2>&1
    done
  done
}
"$csipos" export-nexmon --in "$work/room/test.h5" --out-dir "$work/frames" > /dev/null
start_mosquitto "$work" "allow_anonymous true" "set_tcp_nodelay true"
free_port() { $py -c "import socket; s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(('127.0.0.1', 0)); print(s.getsockname()[1])"; }
# The broker's own round trip: a timestamped message published and received back, QoS 1.
floor_ms=$($py - "$port" <<'PY'
import sys, time, threading
import paho.mqtt.client as mqtt
port = int(sys.argv[1])
got, times = threading.Event(), []
sub = mqtt.Client(client_id="floor-sub")
sub.on_message = lambda c, u, m: (times.append(time.perf_counter() - float(m.payload)), got.set())
sub.connect("127.0.0.1", port); sub.subscribe("floor/#", 1); sub.loop_start()
pub = mqtt.Client(client_id="floor-pub"); pub.connect("127.0.0.1", port); pub.loop_start()
time.sleep(0.3)
for i in range(500):
    got.clear(); pub.publish("floor/x", repr(time.perf_counter()), qos=1); got.wait(1); time.sleep(0.002)
times.sort()
print(f"{1e3 * times[len(times) // 2]:.3f} {1e3 * times[int(0.99 * (len(times) - 1))]:.3f}")
PY
)
cpu_s() {  # user + system CPU seconds of the agents and the service so far
  local total=0 p
  for p in "${pids[@]}"; do total=$((total + $(awk '{print $14 + $15}' "/proc/$p/stat"))); done
  $py -c "import os; print($total / os.sysconf('SC_CLK_TCK'))"
}
# One configuration: APS agents of THREADS threads, RATE packets/s per AP, RUNS runs; a JSON
# line per run into runs.jsonl, tagged with the configuration.
measure() {
  local aps=$1 rate=$2 threads=$3 hidden=$4 precision=$5 tag=$6 b f k i
  local targets=()
  networks "$hidden"
  pids=()
  for ((b = 1; b <= aps; b++)); do
    local udp
    udp=$(free_port)
    "$csipos" agent --site bench --ap "AP$b" --model "$work/$hidden/n$((b - 1))0.ckpt" --model "$work/$hidden/n$((b - 1))1.ckpt" \
      --listen "127.0.0.1:$udp" --port "$port" --threads "$threads" --precision "$precision" 2> "$work/agent$b.txt" &
    pids+=($!)
    targets+=("$work/frames/AP$b.pcap=127.0.0.1:$udp")
  done
  "$csipos" fusion-service --site bench --port "$port" --aps $(seq -f "AP%g" 1 "$aps") 2> "$work/service.txt" &
  pids+=($!)
  for ((b = 1; b <= aps; b++)); do  # (the files appear when each agent has started)
    f=$work/agent$b.txt
    for ((k = 0; k < 300; k++)); do grep -q "listening on UDP" "$f" && break; sleep 0.1; done
    grep -q "listening on UDP" "$f" || { cat "$f" >&2; exit 1; }
  done
  local cpu_before wall_before
  cpu_before=$(cpu_s)
  wall_before=$(date +%s.%N)
  for ((i = 0; i < runs; i++)); do
    "$build/bench/bench_live_latency" --port "$port" --site bench --rate "$rate" --seconds "$seconds" "${targets[@]}" \
      | $py -c "import json, sys; r = json.loads(sys.stdin.read()); r['threads'] = $threads; print(json.dumps(r))" >> "$work/runs-$tag.jsonl"
  done
  echo "$($py -c "print(($(cpu_s) - $cpu_before) / ($(date +%s.%N) - $wall_before))")" > "$work/cores-$tag"
  kill "${pids[@]}"
  wait "${pids[@]}" 2>/dev/null || true
  grep -h "packet to report" "$work"/agent[0-9].txt > "$work/view-$tag.txt" || true
  rm -f "$work"/agent[0-9].txt
}
# One AP's agent (its own host in a deployment: both cores); then four agents sharing the
# cores with everything else, at the goal's rate and at a quarter of it; then four at the goal's
# rate with networks of 39 % and 21 % of the default's weights (0.83 M and 0.46 M of 2.2 M).
configs=${CONFIGS:-"1:$rate:2 4:$rate:1 4:$((rate / 4)):1 4:$rate:1:512-256-256-128-128 4:$rate:1:256-256-128-128-128 4:$rate:1:256-256-128-128-128:f16"}
tags=()
for c in $configs; do
  IFS=: read -r a r t h p <<< "$c"
  h=${h:-$default_hidden}
  p=${p:-f32}
  tags+=("$a:$r:$t:$h:$p")
  measure "$a" "$r" "$t" "$h" "$p" "$a-$r-$t-$h-$p"
done
$py - "$work" "$floor_ms" "$seconds" "$runs" "${tags[@]}" <<'PY'
import json, statistics, sys
work, floor, seconds, runs = sys.argv[1:5]
floor50, floor99 = map(float, floor.split())
print("## Live latency: UDP frame to published position\n")
print(f"`csipos agent`s (two per-TX networks each, 1024 compact features, the hidden widths and weight precision of each row), "
      f"`csipos fusion-service` (Gaussian conflation + tracking), mosquitto and the sender, all on this machine's 2 cores; "
      f"{seconds} s per run, medians of {runs} runs. The sender sends every AP's frames of a packet in one burst (one "
      f"transmission reaches every AP at once) and times the packet's position from that burst. Cores: the agents' and the "
      f"service's CPU time over the runs' wall time (the sender's 2 s of settling per run included).\n")
print("| APs | threads per agent | hidden widths | weights | packets/s per AP | positions / packets | p50 [ms] | p90 [ms] | p99 [ms] | max [ms] | cores used | goal p99 |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
for c in sys.argv[5:]:
    aps, rate, threads, hidden, precision = c.split(":")
    tag = c.replace(":", "-")
    rs = [json.loads(l) for l in open(f"{work}/runs-{tag}.jsonl")]
    med = lambda k: statistics.median(r[k] for r in rs)
    cores = float(open(f"{work}/cores-{tag}").read())
    print(f"| {aps} | {threads} | {hidden} | {precision} | {med('rate'):.0f} | {med('positions'):.0f} / {rs[0]['packets']} | "
          f"{med('p50_ms'):.2f} | {med('p90_ms'):.2f} | {med('p99_ms'):.2f} | {med('max_ms'):.1f} | {cores:.2f} | 5 ms |")
print(f"\nThe floor: the broker's own publish-to-subscriber round trip on loopback (QoS 1, paho): p50 {floor50:.2f} ms, "
      f"p99 {floor99:.2f} ms; a report and then a position each cross it once.")
for c in sys.argv[5:]:
    aps, rate, threads, hidden, precision = c.split(":")
    print(f"\nAgents' own view, {aps} AP(s) at {rate} packets/s, {threads} thread(s) each, {hidden} {precision}:\n")
    for line in open(f"{work}/view-{c.replace(':', '-')}.txt"):
        print("    " + line.strip())
PY
