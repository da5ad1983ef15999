#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The live system end to end on loopback: a simulated two-AP campaign written as the
# Nexmon UDP frames its APs would send (`csipos export-nexmon`), sent over UDP to two `csipos
# agent`s (one per AP, each running its AP's two per-TX networks), their reports through
# mosquitto (users, ACLs, persistence) to `csipos fusion-service`:
#   1. the positions equal `csipos predict` + `csipos fuse` offline on the rows the frames carry,
#      and the agents map no LibTorch;
#   2. an agent killed and restarted: the service fuses the remaining AP meanwhile and says so;
#   3. the broker restarted mid-run: no report lost or duplicated in the published positions;
#   4. the broker frozen (SIGSTOP): an agent holds at most --max-queued unacknowledged reports,
#      drops and counts the rest, and exits 0 once the broker acknowledges what it holds.
set -euo pipefail
csipos=$1
here=$(cd "$(dirname "$0")" && pwd)
fail() { echo "FAIL: $*" >&2; exit 1; }
source "$here/mosquitto_support.sh"
begin_live_test
py=/usr/bin/python3
free_port() { $py -c "import socket; s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(('127.0.0.1', 0)); print(s.getsockname()[1])"; }

# Two APs, two TX antennas each: four small networks; the test rows as frames.
"$csipos" simulate --scenario livingroom-multipoint --out "$work/mp" --train 300 --test 300 >/dev/null 2>&1
for b in 0 1; do
  for t in 0 1; do
    "$csipos" train --train "$work/mp/train.h5" --out "$work/ap$b-tx$t.ckpt" --ap $b --tx $t --quiet \
      --hidden 32 32 16 16 16 --epochs 2 --batch 32 --grid 6 --threads 2 >/dev/null 2>&1
  done
done
"$csipos" export-nexmon --in "$work/mp/test.h5" --out-dir "$work/frames" > "$work/export.txt"
grep -q "300 rows as 4800 Nexmon 4366c0 frames (2 AP captures" "$work/export.txt" || fail "export: $(cat "$work/export.txt")"
# Offline, on the rows the frames carry (the chip's number format applied).
for b in 0 1; do
  for t in 0 1; do "$csipos" predict --model "$work/ap$b-tx$t.ckpt" --in "$work/frames/rows.h5" --out "$work/p$b$t.h5" >/dev/null; done
done
"$csipos" fuse --method gauss --pred "$work/p00.h5" --pred "$work/p01.h5" --pred "$work/p10.h5" --pred "$work/p11.h5" \
  --out "$work/fused.h5" >/dev/null

# The broker: an AP's agent writes only its own reports, the service reads reports and writes
# positions; persistence on, so a restart keeps sessions and queued messages.
write_lab_users "$work"
start_mosquitto "$work" "allow_anonymous false" "password_file $work/passwd" "acl_file $work/acl" \
  "persistence true" "persistence_location $work/" || fail "no broker"
udp1=$(free_port)
udp2=$(free_port)

agent() {  # agent N PHASE [OPTIONS...]: AP N's agent on its UDP port, in the background; sets agent_pid
  local n=$1 phase=$2 udp
  shift 2
  udp=$([[ $n == 1 ]] && echo "$udp1" || echo "$udp2")
  "$csipos" agent "$@" --site lab --ap "AP$n" --model "$work/ap$((n - 1))-tx0.ckpt" --model "$work/ap$((n - 1))-tx1.ckpt" \
    --listen "127.0.0.1:$udp" --port "$port" --username "ap$n" --password-file "$work/ap$n.pw" --idle-exit 3 \
    --threads 1 >> "$work/agent$n-$phase.txt" 2>&1 &
  agent_pid=$!
  pids+=("$agent_pid")
}
service() {  # service PHASE OPTIONS...: in the background; sets service_pid
  local phase=$1
  shift
  "$csipos" fusion-service --site lab --port "$port" --username fusion --password-file "$work/fusion.pw" --no-track \
    --client-id "fusion-$phase" --positions-out "$work/pos-$phase.jsonl" "$@" 2> "$work/service-$phase.txt" &
  service_pid=$!
  pids+=("$service_pid")
}
wait_for() {  # wait_for FILE TEXT: until the file holds the text (30 s at most: tests run side by side)
  local i
  for ((i = 0; i < 300; i++)); do grep -q "$2" "$1" 2>/dev/null && return 0; sleep 0.1; done
  fail "'$1' never said '$2': $(cat "$1" 2>/dev/null)"
}
finish() {  # finish PHASE PID...: each must exit 0; then the service is stopped (SIGTERM flushes) and must exit 0
  local phase=$1 p
  shift
  for p in "$@"; do wait "$p" || fail "a process of phase $phase failed: $(cat "$work"/*-"$phase".txt)"; done
  kill -TERM "$service_pid"
  wait "$service_pid" || fail "the service of phase $phase failed: $(cat "$work/service-$phase.txt")"
}
send() {  # send SPEED: every frame to the two agents
  $py "$here/send_nexmon_frames.py" --speed "$1" "$work/frames/AP1.pcap=127.0.0.1:$udp1" "$work/frames/AP2.pcap=127.0.0.1:$udp2"
}

# 1. Frames -> agents -> broker -> service equals the offline result.
service equal --aps AP1 AP2 --wait 2  # a set completes when both APs reported; 2 s only for a lagging agent
wait_for "$work/service-equal.txt" "listening on"
agent 1 equal; a1=$agent_pid
agent 2 equal; a2=$agent_pid
wait_for "$work/agent1-equal.txt" "listening on UDP"
wait_for "$work/agent2-equal.txt" "listening on UDP"
# The agent runs its networks' inference form: no LibTorch in the process (csipos execs csipos-agent).
grep -q "csipos-agent" "/proc/$a1/maps" || fail "agent 1 is not csipos-agent: $(grep -m1 csipos "/proc/$a1/maps")"
# Nor HTTP (the fusion service's map page, csipos-live), nor libpcap (opened by --replay only).
if grep -q "libtorch\|libc10\|libcpp-httplib\|libpcap" "/proc/$a1/maps"; then
  fail "agent 1 maps LibTorch, HTTP or libpcap: $(grep -m1 "libtorch\|libc10\|libcpp-httplib\|libpcap" "/proc/$a1/maps")"
fi
send 20 >/dev/null   # 300 rows over 54 s of capture: 2.7 s
finish equal "$a1" "$a2"
grep -q "0 rejected" "$work/service-equal.txt" || fail "service: $(cat "$work/service-equal.txt")"
$py - "$work" <<'PY'
import json, re, sys
import h5py, numpy as np
w = sys.argv[1]
# Every packet's frames reach both agents, except a rare frame a busy 2-core machine drops on
# UDP before an agent reads it (the kernel's RcvbufErrors): such a packet is fused from one AP
# and left out of the comparison; more than 2 % of them fails.
published = [int(re.search(r"(\d+) reports published", open(f"{w}/agent{n}-equal.txt").read()).group(1)) for n in (1, 2)]
assert min(published) >= 294, f"agents published {published} of 300 reports"
pos = [json.loads(l) for l in open(f"{w}/pos-equal.jsonl")]
with h5py.File(f"{w}/fused.h5") as f:
    ref, rows = f["positions_est"][()], f["source_row"][()]
seqs = [p["sequence"] for p in pos]
assert len(seqs) == len(set(seqs)) and set(seqs) <= set(range(300)), "a packet fused twice"
both = [p for p in pos if p["aps"] == ["AP1", "AP2"]]
assert len(both) >= 600 - 300 - (600 - sum(published)) and all(p["maps"] == 4 for p in both), (len(both), published)
at = {int(r): k for k, r in enumerate(rows)}
err = max(np.abs(np.array(p["position"]) - ref[at[p["sequence"]]]).max() for p in both)
# The agents run the networks' Torch-free form, csipos predict LibTorch's: float rounding apart.
assert err < 1e-5, f"live positions differ from csipos predict + fuse by {err} m"
print(f"UDP frames -> 2 agents -> broker -> service: {len(both)} of 300 positions (from both APs) equal csipos predict "
      f"+ fuse to {err:.1e} m; agents published {published}")
PY

# 2. AP2's agent killed mid-run and restarted: the service goes on with AP1 and says so.
service kill --wait 1 --ap-timeout 1.5  # generous: agents lag on a loaded machine
wait_for "$work/service-kill.txt" "listening on"
agent 1 kill; a1=$agent_pid
agent 2 kill; a2=$agent_pid
wait_for "$work/agent2-kill.txt" "listening on UDP"
send 4 >/dev/null & sender=$!   # 13 s
pids+=("$sender")
sleep 4
kill -9 "$a2"
wait "$a2" 2>/dev/null || true
sleep 3
agent 2 kill; a2=$agent_pid
finish kill "$sender" "$a1" "$a2"
wait_for "$work/service-kill.txt" "now fusing 1 AP(s): AP1 (was AP1, AP2)"
grep -q "now fusing 2 AP(s): AP1, AP2 (was AP1)" "$work/service-kill.txt" || fail "AP2 never came back: $(cat "$work/service-kill.txt")"
$py - "$work" <<'PY'
import json, sys
pos = [json.loads(l) for l in open(f"{sys.argv[1]}/pos-kill.jsonl")]
alone = [p["sequence"] for p in pos if p["aps"] == ["AP1"]]
both = [p["sequence"] for p in pos if p["aps"] == ["AP1", "AP2"]]
# Both APs before the kill, AP1 alone while AP2 was down, both again after its restart (the
# first packets may go alone too: the service starts without --aps and has not heard AP2 yet).
outage = [a for a in alone if a > 10]
assert len(outage) >= 10 and any(b < min(outage) for b in both) and any(b > max(outage) for b in both), (alone, len(both))
assert len(set(p["sequence"] for p in pos)) == len(pos) == 300, "a packet lost or fused twice"
print(f"agent AP2 killed and restarted: {len(outage)} of 300 packets fused from AP1 alone meanwhile, the rest from both")
PY

# 3. The broker restarted mid-run: QoS 1 and persistent sessions lose and duplicate nothing.
service restart --aps AP1 AP2 --wait 20 --max-open 1000  # an outage's packets wait, all of them
wait_for "$work/service-restart.txt" "listening on"
agent 1 restart; a1=$agent_pid
agent 2 restart; a2=$agent_pid
wait_for "$work/agent2-restart.txt" "listening on UDP"
send 4 >/dev/null & sender=$!
pids+=("$sender")
sleep 4
kill "$broker"
wait "$broker" 2>/dev/null || true
sleep 2
restart_mosquitto "$work" || fail "the broker did not restart"
finish restart "$sender" "$a1" "$a2"
grep -q "broker: .*reconnecting" "$work/service-restart.txt" || fail "the service never lost the broker: $(cat "$work/service-restart.txt")"
for n in 1 2; do
  grep -q "not acknowledged" "$work/agent$n-restart.txt" && fail "agent $n lost reports: $(cat "$work/agent$n-restart.txt")"
done
# What MQTT must not lose: every report an agent published reaches the service once (a QoS 1
# redelivery of a report whose packet was already fused counts as a duplicate, and is dropped). A
# frame lost on the UDP side before an agent (a busy 2-core machine) is not the broker's: that
# packet is fused from the other AP after --wait.
$py - "$work" <<'PY'
import json, re, sys
w = sys.argv[1]
published = [int(re.search(r"(\d+) reports published", open(f"{w}/agent{n}-restart.txt").read()).group(1)) for n in (1, 2)]
service = open(f"{w}/service-restart.txt").read()
decoded, late, dups = (int(re.search(p, service).group(1)) for p in
                       (r"(\d+) reports decoded", r"(\d+) late", r"(\d+) duplicates"))
assert decoded - late - dups == sum(published), f"published {published}, the service decoded {decoded} ({late} late, {dups} duplicates)"
pos = [json.loads(l) for l in open(f"{w}/pos-restart.jsonl")]
seqs = [p["sequence"] for p in pos]
assert len(seqs) == len(set(seqs)) == 300, "a packet lost or fused twice"
both = sum(p["aps"] == ["AP1", "AP2"] for p in pos)
assert both >= sum(published) - 300, (both, published)
print(f"broker restarted mid-run: the agents' {published} reports all reached the service once; 300 of 300 packets "
      f"fused once, {both} from both APs ({600 - sum(published)} reports never made: frames lost before the agents)")
PY
grep -h "duplicates" "$work/service-restart.txt" | tail -1

# 4. The broker frozen while the frames come: no acknowledgements, so each agent keeps 20
# reports in flight (--max-queued 20) and drops the rest, counted; thawed, the broker
# acknowledges the 20 and the agents exit 0.
agent 1 frozen --max-queued 20; a1=$agent_pid
agent 2 frozen --max-queued 20; a2=$agent_pid
wait_for "$work/agent1-frozen.txt" "listening on UDP"
wait_for "$work/agent2-frozen.txt" "listening on UDP"
kill -STOP "$broker"
send 8 >/dev/null
kill -CONT "$broker"
for n in 1 2; do
  wait "$([[ $n == 1 ]] && echo "$a1" || echo "$a2")" || fail "agent $n with the broker frozen: $(cat "$work/agent$n-frozen.txt")"
  line=$(grep "packets;" "$work/agent$n-frozen.txt")
  $py - "$line" <<'PY' || fail "agent $n with the broker frozen: $line"
import re, sys
line = sys.argv[1]
packets, published = (int(re.search(p, line).group(1)) for p in (r"(\d+) packets;", r"(\d+) reports published"))
dropped = int(re.search(r"(\d+) reports dropped: 20 awaited the broker \(--max-queued\)", line).group(1))
assert published == 20 and published + dropped == packets and packets > 250, (packets, published, dropped)
print(f"broker frozen: {published} reports held for it, {dropped} dropped and counted, of {packets} packets")
PY
done
echo "PASS"
