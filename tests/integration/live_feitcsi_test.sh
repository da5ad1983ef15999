#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Wi-Fi 6 end to end on loopback: a simulated two-AP HE-SU 160 MHz campaign (W = 2048) written
# as the FeitCSI records two AX210s would have logged (feitcsi_records.py), imported with its
# ground truth, one network per AP trained on it; then the test records into two `csipos agent
# --format feitcsi`s - AP1 replaying its file, AP2 following a file while it is written - through
# mosquitto to `csipos fusion-service`:
#   1. the positions equal `csipos predict` + `csipos fuse` offline on the imported test rows;
#   2. an agent on FeitCSI's UDP server (a stand-in that checks the options it is sent, sends
#      each record as a datagram and waits for "stop") publishes a report per record.
set -euo pipefail
csipos=$1
here=$(cd "$(dirname "$0")" && pwd)
fail() { echo "FAIL: $*" >&2; exit 1; }
source "$here/mosquitto_support.sh"
begin_live_test
py=/usr/bin/python3

"$csipos" simulate --scenario livingroom-multipoint --bandwidth-mhz 160 --format he --out "$work/sim" --train 240 --test 60 \
  >/dev/null 2>&1
mkdir -p "$work/train" "$work/test"
$py "$here/feitcsi_records.py" "$work/sim/train.h5" "$work/train"
$py "$here/feitcsi_records.py" "$work/sim/test.h5" "$work/test"
for ap in AP1 AP2; do
  for part in train test; do
    "$csipos" import feitcsi --capture "$work/$part/$ap.csi" --carrier-mhz 5210 --gt "$work/$part/gt.csv" --max-gap-s 100 --ap-name "$ap" \
      --out "$work/$part-$ap.h5" > "$work/import-$part-$ap.txt" || fail "import: $(cat "$work/import-$part-$ap.txt")"
  done
  grep -q "wrote '.*': 60 rows, 4 x 2 antennas, W = 2048 (1960 trained tones)" "$work/import-test-$ap.txt" ||
    fail "the test import: $(cat "$work/import-test-$ap.txt")"
  "$csipos" train --train "$work/train-$ap.h5" --out "$work/$ap.ckpt" --quiet --hidden 32 32 16 16 16 --epochs 2 --batch 32 \
    --grid 6 --threads 2 >/dev/null 2>&1
  "$csipos" predict --model "$work/$ap.ckpt" --in "$work/test-$ap.h5" --out "$work/p-$ap.h5" >/dev/null
done
"$csipos" fuse --method gauss --pred "$work/p-AP1.h5" --pred "$work/p-AP2.h5" --out "$work/fused.h5" >/dev/null

write_lab_users "$work"
start_mosquitto "$work" "allow_anonymous false" "password_file $work/passwd" "acl_file $work/acl" || fail "no broker"
agent() {  # agent N LOG INPUT...: AP N's agent in the background; sets agent_pid
  local n=$1 log=$2
  shift 2
  "$csipos" agent --format feitcsi "$@" --site lab --ap "AP$n" --model "$work/AP$n.ckpt" --port "$port" --username "ap$n" \
    --password-file "$work/ap$n.pw" --idle-exit 3 --threads 1 > "$work/$log.txt" 2>&1 &
  agent_pid=$!
  pids+=("$agent_pid")
}
wait_for() {  # wait_for FILE TEXT
  local i
  for ((i = 0; i < 300; i++)); do grep -q "$2" "$1" 2>/dev/null && return 0; sleep 0.1; done
  fail "'$1' never said '$2': $(cat "$1" 2>/dev/null)"
}

# 1. Replay and follow -> broker -> service equals the offline result. FeitCSI records carry no
#    802.11 sequence number: the agents number the records, the same rows on both files.
"$csipos" fusion-service --site lab --port "$port" --username fusion --password-file "$work/fusion.pw" --no-track \
  --aps AP1 AP2 --wait 10 --positions-out "$work/pos.jsonl" 2> "$work/service.txt" &
service=$!
pids+=("$service")
wait_for "$work/service.txt" "listening on"
: > "$work/growing.csi"
agent 1 agent1 --replay "$work/test/AP1.csi" --rate 0; a1=$agent_pid
agent 2 agent2 --follow "$work/growing.csi"; a2=$agent_pid
wait_for "$work/agent2.txt" "following"
$py - "$work/test/AP2.csi" "$work/growing.csi" <<'PY'
import sys, time
data = open(sys.argv[1], "rb").read()
with open(sys.argv[2], "ab", buffering=0) as out:  # as FeitCSI appends: in pieces, records cut anywhere
    for i in range(0, len(data), 100_000):
        out.write(data[i:i + 100_000])
        time.sleep(0.02)
PY
wait "$a1" || fail "agent 1: $(cat "$work/agent1.txt")"
wait "$a2" || fail "agent 2: $(cat "$work/agent2.txt")"
kill -TERM "$service"
wait "$service" || fail "service: $(cat "$work/service.txt")"
for n in 1 2; do grep -q "60 reports published" "$work/agent$n.txt" || fail "agent $n: $(cat "$work/agent$n.txt")"; done
$py - "$work" <<'PY'
import json, sys
import h5py, numpy as np
w = sys.argv[1]
pos = [json.loads(l) for l in open(f"{w}/pos.jsonl")]
with h5py.File(f"{w}/fused.h5") as f:
    ref = f["positions_est"][()]
assert len(pos) == 60 and all(p["aps"] == ["AP1", "AP2"] for p in pos), [p["aps"] for p in pos][:5]
# The agents number the records from 1.
err = max(np.abs(np.array(p["position"]) - ref[p["sequence"] - 1]).max() for p in pos)
assert err < 1e-5, f"live positions differ from csipos predict + fuse by {err} m"
print(f"HE160 FeitCSI records, replayed and followed -> 2 agents -> broker -> service: 60 positions equal csipos predict + fuse to {err:.1e} m")
PY

# 2. FeitCSI's UDP server: the agent sends FeitCSI's options, receives the records, says stop.
server_port=$($py -c "import socket; s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(('127.0.0.1', 0)); print(s.getsockname()[1])")
$py - "$work/test/AP1.csi" "$server_port" > "$work/server.txt" 2>&1 <<'PY' &
import socket, struct, sys
data = open(sys.argv[1], "rb").read()
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.bind(("127.0.0.1", int(sys.argv[2])))
s.settimeout(30)
args, agent = s.recvfrom(1024)
assert args == b"--frequency 5210 --channel-width 160 --format HESU", args
at = 0
while at < len(data):
    n = 272 + struct.unpack_from("<I", data, at)[0]
    s.sendto(data[at:at + n], agent)
    at += n
stop, _ = s.recvfrom(1024)
print("server: got", stop.decode())
PY
server=$!
pids+=("$server")
sleep 0.3
agent 1 agent-udp --feitcsi-server "127.0.0.1:$server_port" --feitcsi-args "--frequency 5210 --channel-width 160 --format HESU"
wait "$agent_pid" || fail "agent on FeitCSI's server: $(cat "$work/agent-udp.txt")"
wait "$server" || fail "FeitCSI's stand-in: $(cat "$work/server.txt")"
grep -q "server: got stop" "$work/server.txt" || fail "the agent did not say stop: $(cat "$work/server.txt")"
# A datagram may be lost on a loaded machine (UDP); the records are 64 kB.
$py - "$work/agent-udp.txt" <<'PY'
import re, sys
text = open(sys.argv[1]).read()
published = int(re.search(r"(\d+) reports published", text).group(1))
assert published >= 57, text
print(f"FeitCSI's UDP server -> agent: {published} of 60 records reported; stop sent")
PY

# 3. A followed file truncated (FeitCSI restarted with the same --output-file) and then replaced
#    (a log rotated): the agent reads each again from its start, says so, and loses no record.
: > "$work/rotated.csi"
agent 2 agent-rotated --follow "$work/rotated.csi"
wait_for "$work/agent-rotated.txt" "following"
$py - "$work/test/AP2.csi" "$work/rotated.csi" <<'PY'
import os, struct, sys, time
data = open(sys.argv[1], "rb").read()
ends = [0]
while ends[-1] < len(data):
    ends.append(ends[-1] + 272 + struct.unpack_from("<I", data, ends[-1])[0])
third = [data[ends[20 * k]:ends[20 * k + 20]] for k in range(3)]
path = sys.argv[2]
open(path, "ab").write(third[0])
time.sleep(0.5)
open(path, "wb").close()  # truncated: the tool starts again
time.sleep(0.5)
open(path, "ab").write(third[1])
time.sleep(0.5)
os.rename(path, path + ".1")  # rotated: a new file under the name
time.sleep(0.3)
open(path, "ab").write(third[2])
PY
wait "$agent_pid" || fail "agent following a rotated file: $(cat "$work/agent-rotated.txt")"
grep -q "'.*rotated.csi' was truncated; reading it again from its start" "$work/agent-rotated.txt" &&
  grep -q "'.*rotated.csi' was replaced by another file; reading it again from its start" "$work/agent-rotated.txt" &&
  grep -q "60 reports published.*; '.*rotated.csi' reopened 2 times (truncated or replaced; 0 bytes of a record cut short)" \
    "$work/agent-rotated.txt" || fail "a rotated file: $(cat "$work/agent-rotated.txt")"
echo "a followed file truncated, then replaced: read again from its start each time, 60 of 60 records reported"
