#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The live system's messages when something is wrong around it, each one line naming the flag,
# file or value and why, with its exit status:
#   1. credentials the broker refuses: an error, no "reconnecting"; a password file others can
#      read: a warning; a missing one: the system's reason;
#   2. --http on a port already taken: the system's reason;
#   3. an agent whose reports the broker's ACL refuses exits 1 and says so;
#   4. an agent whose frames make no packet (another bandwidth) says so while it runs;
#   5. the service whose APs all went silent says so in words;
#   6. usage errors name the flags (--aps listed twice, --wait 0), and an unknown command lists the
#      commands;
#   7. docs/deploy.md's two-agent replay, as written but at --rate 10 (for time) and on this
#      broker: every packet fused from both APs with the service's default --wait;
#   8. reports no network of this site can produce (a mean far outside its area, a variance wider
#      than it) are rejected, counted and said while the service runs;
#   9. maps on another grid than the one the service fuses on (another room's, of the same cell
#      count) are rejected by the grid id the agents' reports carry; on the networks' own grid
#      every packet is fused;
#  10. a new user's slips: --positions-out over one of the service's inputs, a password file that
#      is a directory or has no user, a missing CA file, an absurd --connect-timeout, flags of one
#      agent input given with another, --http without a host; an agent with no frame honours
#      --idle-exit; a replayed capture cut short or sent to another port says so; two services of
#      one client id are told why the broker keeps closing them.
set -euo pipefail
csipos=$1
here=$(cd "$(dirname "$0")" && pwd)
fail() { echo "FAIL: $*" >&2; exit 1; }
source "$here/mosquitto_support.sh"
begin_live_test
write_lab_users "$work"
start_mosquitto "$work" "allow_anonymous false" "password_file $work/passwd" "acl_file $work/acl" || fail "no broker"
expect() {  # expect RC LOGFILE TEXT: the last command's status and a line of its output
  [[ $rc -eq $1 ]] && grep -qF -- "$3" "$2" || fail "expected exit $1 and '$3'; got $rc: $(cat "$2")"
}

# 1. Credentials.
echo wrong > "$work/wrong.pw"; chmod 600 "$work/wrong.pw"
set +e
"$csipos" fusion-service --site lab --port "$port" --username fusion --password-file "$work/wrong.pw" --idle-exit 1 2> "$work/1.txt"; rc=$?
set -e
expect 1 "$work/1.txt" "not authorised (user or password refused)"
! grep -q "reconnecting" "$work/1.txt" || fail "a refused login printed 'reconnecting': $(cat "$work/1.txt")"
set +e
"$csipos" fusion-service --site lab --port "$port" --username fusion --password-file "$work/none.pw" --idle-exit 1 2> "$work/1b.txt"; rc=$?
set -e
expect 1 "$work/1b.txt" "cannot read the MQTT password from '$work/none.pw': No such file or directory"
cp "$work/fusion.pw" "$work/open.pw"; chmod 644 "$work/open.pw"
"$csipos" fusion-service --site lab --port "$port" --username fusion --password-file "$work/open.pw" --idle-exit 1 2> "$work/1c.txt"
grep -q "warning: the password file '$work/open.pw' is readable by others (mode 0644); chmod 600 it" "$work/1c.txt" ||
  fail "no warning for a readable password file: $(cat "$work/1c.txt")"
! grep -q "warning" "$work/1.txt" || fail "a private password file warned: $(cat "$work/1.txt")"

# 2. --http on a taken port: the system's reason.
taken=$(/usr/bin/python3 -c "import socket; s = socket.socket(); s.bind(('127.0.0.1', 0)); print(s.getsockname()[1])")
/usr/bin/python3 -c "import socket, time; s = socket.socket(); s.bind(('127.0.0.1', $taken)); s.listen(); time.sleep(30)" &
holder=$!
pids+=("$holder")
sleep 0.3
set +e
"$csipos" fusion-service --site lab --port "$port" --username fusion --password-file "$work/fusion.pw" --http "127.0.0.1:$taken" \
  --idle-exit 1 2> "$work/2.txt"; rc=$?
set -e
expect 1 "$work/2.txt" "map page 127.0.0.1:$taken: Address already in use"
kill "$holder"

# Small networks of one AP, and its test rows as Nexmon frames at 80 MHz and at 20 MHz.
"$csipos" simulate --scenario lab-los --out "$work/sim" --train 200 --test 40 >/dev/null 2>&1
"$csipos" train --train "$work/sim/train.h5" --out "$work/ap1.ckpt" --quiet --hidden 16 16 16 16 16 --epochs 1 --batch 32 --grid 4 \
  --threads 1 >/dev/null 2>&1
"$csipos" export-nexmon --in "$work/sim/test.h5" --out-dir "$work/frames" >/dev/null
"$csipos" simulate --scenario lab-los --bandwidth-mhz 20 --out "$work/sim20" --train 5 --test 120 >/dev/null 2>&1
"$csipos" export-nexmon --in "$work/sim20/test.h5" --out-dir "$work/frames20" >/dev/null

# 3. Reports the broker refuses (ap2 may write only AP2's topics): lost, exit 1.
set +e
"$csipos" agent --site lab --ap AP1 --model "$work/ap1.ckpt" --replay "$work/frames/AP1.pcap" --rate 0 --port "$port" \
  --username ap2 --password-file "$work/ap2.pw" 2> "$work/3.txt"; rc=$?
set -e
expect 1 "$work/3.txt" "agent AP1: the broker refused 40 of 40 reports (lost; does its ACL let this user write csipos/v1/lab/reports/AP1/#?)"

# 4. Frames of another bandwidth: said while it runs (the replay takes ~20 s at --rate 5; the
#    note comes after 5 s), not only at exit.
"$csipos" agent --site lab --ap AP1 --model "$work/ap1.ckpt" --replay "$work/frames20/AP1.pcap" --rate 5 --port "$port" \
  --username ap1 --password-file "$work/ap1.pw" 2> "$work/4.txt" &
a4=$!
pids+=("$a4")
for ((i = 0; i < 150; i++)); do grep -q "no packet so far" "$work/4.txt" && break; sleep 0.1; done
kill -0 "$a4" 2>/dev/null || fail "the agent ended before its note: $(cat "$work/4.txt")"
grep -q "agent AP1: .* frames and no packet so far: read .* dropped: .*bandwidth" "$work/4.txt" || fail "no note of frames without packets: $(cat "$work/4.txt")"
kill -TERM "$a4"; wait "$a4" || true

# 4b. Networks of another AP: refused unless it is a stand-in, before anything is published.
set +e
"$csipos" agent --site lab --ap AP2 --model "$work/ap1.ckpt" --replay "$work/frames/AP1.pcap" --port "$port" \
  --username ap2 --password-file "$work/ap2.pw" 2> "$work/4b.txt"; rc=$?
set -e
expect 2 "$work/4b.txt" "--ap AP2, but the networks were trained on AP 'AP1' ('$work/ap1.ckpt'): give --ap AP1, or --allow-other-ap"

# 4c. A whole capture and not one packet (frames naming another chip than --chip): exit 1, said.
set +e
"$csipos" agent --site lab --ap AP1 --model "$work/ap1.ckpt" --replay "$work/frames/AP1.pcap" --chip 4358 --rate 0 --port "$port" \
  --username ap1 --password-file "$work/ap1.pw" 2> "$work/4c.txt"; rc=$?
set -e
expect 1 "$work/4c.txt" "frames of '$work/frames/AP1.pcap' and not one packet for the networks: read"
grep -q "of chip 4366c0 by its header, not --chip's" "$work/4c.txt" || fail "4c: $(cat "$work/4c.txt")"
# 5. Every AP silent: the service says so in words.
"$csipos" fusion-service --site lab --port "$port" --username fusion --password-file "$work/fusion.pw" --ap-timeout 1 --idle-exit 4 \
  --no-track --positions-out "$work/5.jsonl" 2> "$work/5.txt" &
s5=$!
pids+=("$s5")
for ((i = 0; i < 300; i++)); do grep -q "listening on" "$work/5.txt" && break; sleep 0.1; done
# A second instance given the same --positions-out: refused at start (each would replace the other's).
set +e
"$csipos" fusion-service --site lab --port "$port" --username fusion --password-file "$work/fusion.pw" --idle-exit 1 \
  --positions-out "$work/5.jsonl" 2> "$work/5b.txt"; rc=$?
set -e
expect 1 "$work/5b.txt" "another csipos run is writing '$work/5.jsonl' (it holds '$work/.5.jsonl.lock')"
# A capture of a format the agent cannot read: the error says what it is.
printf 'type,role,mac\nCSI_DATA,STA,aa:bb:cc:dd:ee:ff\n' > "$work/esp.csv"
set +e
"$csipos" agent --site lab --ap AP1 --model "$work/ap1.ckpt" --replay "$work/esp.csv" --port "$port" \
  --username ap1 --password-file "$work/ap1.pw" 2> "$work/5c.txt"; rc=$?
set -e
expect 1 "$work/5c.txt" "it reads as an ESP32-CSI-Tool capture, which the agent does not read (csipos import esp32 does)"
"$csipos" agent --site lab --ap AP1 --model "$work/ap1.ckpt" --replay "$work/frames/AP1.pcap" --rate 0 --port "$port" \
  --username ap1 --password-file "$work/ap1.pw" 2> "$work/5a.txt" || fail "agent: $(cat "$work/5a.txt")"
wait "$s5" || fail "service: $(cat "$work/5.txt")"
grep -q "now fusing no AP: none reported within --ap-timeout 1 s (was AP1)" "$work/5.txt" || fail "silent APs: $(cat "$work/5.txt")"
[[ ! -e $work/.5.jsonl.lock ]] || fail "the service left its --positions-out lock"

# 6. Usage errors name the flags; an unknown command lists the commands.
set +e
"$csipos" fusion-service --site lab --aps AP1 AP1 2> "$work/6.txt"; rc=$?
set -e
expect 2 "$work/6.txt" "csipos fusion-service: --aps: 'AP1' is listed twice"
set +e
"$csipos" frobnicate 2> "$work/6b.txt"; rc=$?
set -e
expect 2 "$work/6b.txt" "csipos: unknown command 'frobnicate'; the commands: agent, evaluate,"
# 7. The docs' replay: two agents started one after the other, every packet fused from both.
"$csipos" simulate --scenario livingroom-multipoint --out "$work/mp" --train 200 --test 60 >/dev/null 2>&1
for b in 0 1; do for t in 0 1; do
  "$csipos" train --train "$work/mp/train.h5" --ap $b --tx $t --out "$work/ap$b-tx$t.ckpt" --quiet --hidden 16 16 16 16 16 --epochs 1 \
    --batch 32 --grid 4 --threads 1 >/dev/null 2>&1
done; done
"$csipos" export-nexmon --in "$work/mp/test.h5" --out-dir "$work/mpframes" >/dev/null
# (--wait 3, as the docs: two agents started independently may start their replays 2 s apart.)
"$csipos" fusion-service --site lab --aps AP1 AP2 --wait 3 --port "$port" --username fusion --password-file "$work/fusion.pw" --no-track \
  --idle-exit 4 --positions-out "$work/doc.jsonl" 2> "$work/7.txt" &
s7=$!
pids+=("$s7")
for ((i = 0; i < 300; i++)); do grep -q "listening on" "$work/7.txt" && break; sleep 0.1; done
"$csipos" agent --site lab --ap AP1 --model "$work/ap0-tx0.ckpt" --model "$work/ap0-tx1.ckpt" --replay "$work/mpframes/AP1.pcap" --rate 10 \
  --port "$port" --username ap1 --password-file "$work/ap1.pw" 2> "$work/7a.txt" &
a7=$!
pids+=("$a7")
"$csipos" agent --site lab --ap AP2 --model "$work/ap1-tx0.ckpt" --model "$work/ap1-tx1.ckpt" --replay "$work/mpframes/AP2.pcap" --rate 10 \
  --port "$port" --username ap2 --password-file "$work/ap2.pw" 2> "$work/7b.txt" || fail "agent AP2: $(cat "$work/7b.txt")"
wait "$a7" || fail "agent AP1: $(cat "$work/7a.txt")"
wait "$s7" || fail "service: $(cat "$work/7.txt")"
grep -q "60 packets (60 with every AP, 0 missing some), 0 late" "$work/7.txt" || fail "the docs' replay: $(cat "$work/7.txt")"
# 8. Implausible reports: the site's area from --floor (the target area), 2 m of margin.
"$csipos" fusion-service --site lab --aps AP1 --port "$port" --username fusion --password-file "$work/fusion.pw" --no-track \
  --http 127.0.0.1:0 --floor "$work/sim/test.h5" --idle-exit 2 --positions-out "$work/8.jsonl" 2> "$work/8.txt" &
s8=$!
pids+=("$s8")
for ((i = 0; i < 300; i++)); do grep -q "listening on" "$work/8.txt" && break; sleep 0.1; done
PYTHONPATH="$here" /usr/bin/python3 - "$port" "$work/ap1.pw" <<'PY'
import sys
import numpy as np
import paho.mqtt.client as mqtt
from live_reports import encode_report
c = mqtt.Client(client_id="implausible", protocol=mqtt.MQTTv5)
c.username_pw_set("ap1", open(sys.argv[2]).read().strip())
c.connect("127.0.0.1", int(sys.argv[1]))
c.loop_start()
ok = [(0, [2.0, 3.0], np.diag([0.04, 0.04]))]
far = [(0, [1e6, 3.0], np.diag([0.04, 0.04]))]
wide = [(0, [2.0, 3.0], np.diag([1e9, 0.04]))]
infos = [c.publish(f"csipos/v1/lab/reports/AP1/dev", encode_report("lab", "AP1", "dev", 10.0 + s, s, 7, est), qos=1)
         for s, est in enumerate([ok, far, wide])]
for i in infos:
    i.wait_for_publish(10)
c.loop_stop(); c.disconnect()
PY
wait "$s8" || fail "service: $(cat "$work/8.txt")"
grep -q "1 reports decoded, 2 rejected (mean outside the site's area by more than --area-margin: 1, variance wider than the site's area: 1)" \
  "$work/8.txt" || fail "implausible reports: $(cat "$work/8.txt")"
[[ $(wc -l < "$work/8.jsonl") -eq 1 ]] || fail "implausible reports were fused: $(cat "$work/8.jsonl")"
grep -q "fusion-service: rejected 1 report(s) so far: mean outside the site's area by more than --area-margin" "$work/8.txt" ||
  fail "the reason was not said while running: $(cat "$work/8.txt")"
# 9. The grid of probability conflation: the networks' (mp, 4 x 4) or another room's (sim, 4 x 4).
for room in sim mp; do
  "$csipos" fusion-service --site lab --aps AP1 --port "$port" --username fusion --password-file "$work/fusion.pw" --no-track \
    --method prob --grid-from "$work/$room/train.h5" --grid 4 --idle-exit 2 --positions-out "$work/9-$room.jsonl" 2> "$work/9-$room.txt" &
  s9=$!
  pids+=("$s9")
  for ((i = 0; i < 300; i++)); do grep -q "listening on" "$work/9-$room.txt" && break; sleep 0.1; done
  "$csipos" agent --site lab --ap AP1 --model "$work/ap0-tx0.ckpt" --model "$work/ap0-tx1.ckpt" --maps --replay "$work/mpframes/AP1.pcap" \
    --rate 0 --port "$port" --username ap1 --password-file "$work/ap1.pw" 2> "$work/9a-$room.txt" || fail "agent: $(cat "$work/9a-$room.txt")"
  wait "$s9" || fail "service: $(cat "$work/9-$room.txt")"
done
id=$(grep -o "grid id [0-9a-f]*" "$work/9a-mp.txt")
grep -q "prob fusion on the maps' grid of 16 points ($id, from '$work/mp/train.h5'" "$work/9-mp.txt" &&
  grep -q "0 reports decoded, 60 rejected (maps on another grid than the service's: 60)" "$work/9-sim.txt" &&
  grep -q "fusion-service: rejected [0-9]* report(s) so far: maps on another grid than the service's" "$work/9-sim.txt" &&
  ! grep -q "$id" "$work/9-sim.txt" &&
  grep -q "60 reports decoded, 0 rejected; 60 packets (60 with every AP" "$work/9-mp.txt" ||
  fail "the maps' grid: $id; $(cat "$work/9-sim.txt" "$work/9-mp.txt")"
# 10. A new user's slips.
cp "$work/mp/test.h5" "$work/floor.h5"
sum=$(md5sum < "$work/floor.h5")
for input in "--floor $work/floor.h5 --http 127.0.0.1:0" "--password-file $work/floor.h5"; do
  set +e
  # shellcheck disable=SC2086
  "$csipos" fusion-service --site lab --port "$port" --username fusion $input --positions-out "$work/floor.h5" --idle-exit 1 2> "$work/10.txt"; rc=$?
  set -e
  expect 1 "$work/10.txt" "'$work/floor.h5' is also an input"
done
[[ $(md5sum < "$work/floor.h5") == "$sum" ]] || fail "--positions-out changed an input"
mkdir -p "$work/pwdir"
set +e
"$csipos" fusion-service --site lab --port "$port" --username fusion --password-file "$work/pwdir" 2> "$work/10b.txt"; rc=$?
set -e
expect 1 "$work/10b.txt" "cannot read the MQTT password from '$work/pwdir': it is a directory"
set +e
"$csipos" fusion-service --site lab --port "$port" --password-file "$work/fusion.pw" 2> "$work/10c.txt"; rc=$?
set -e
expect 2 "$work/10c.txt" "--password-file = '$work/fusion.pw' without a username; give the user too (--username)"
set +e
"$csipos" fusion-service --site lab --port "$port" --tls-ca "$work/none.crt" 2> "$work/10d.txt"; rc=$?
set -e
expect 1 "$work/10d.txt" "cannot use the CA file '$work/none.crt': No such file or directory"
set +e
"$csipos" fusion-service --site lab --port "$port" --tls-ca "$work/fusion.pw" 2> "$work/10d2.txt"; rc=$?
set -e
expect 1 "$work/10d2.txt" "cannot use the CA file '$work/fusion.pw': it holds no PEM certificate"
set +e
"$csipos" fusion-service --site lab --port "$port" --connect-timeout 1e10 2> "$work/10e.txt"; rc=$?
set -e
expect 2 "$work/10e.txt" "--connect-timeout"
grep -q "86400" "$work/10e.txt" || fail "--connect-timeout 1e10: $(cat "$work/10e.txt")"
set +e
"$csipos" fusion-service --site lab --port "$port" --http :18882 2> "$work/10f.txt"; rc=$?
set -e
expect 2 "$work/10f.txt" "--http ':18882': give the host too: 0.0.0.0:18882 (every interface) or 127.0.0.1:18882 (this machine)"
for mix in "--grid 7|--grid, --grid-margin and --grid-file make the grid of --method prob" \
           "--time-window 0.1|--time-window is for --align time" \
           "--no-track --track-q 3|--track-q, --track-initial-speed and --track-max-gap tune the tracker, which --no-track turns off" \
           "--area-margin 5|--area-margin widens the site's area, which --floor (or --grid-from) gives" \
           "--max-open 10000|at most 4096 packets of a device can be open (the number has 12 bits)"; do
  set +e
  # shellcheck disable=SC2086
  "$csipos" fusion-service --site lab --port "$port" ${mix%%|*} 2> "$work/10m.txt"; rc=$?
  set -e
  expect 2 "$work/10m.txt" "${mix#*|}"
done
if [[ -d /proc/self ]]; then  # checked at start, not lost at exit
  set +e
  "$csipos" fusion-service --site lab --port "$port" --positions-out /proc/x.jsonl 2> "$work/10n.txt"; rc=$?
  set -e
  expect 1 "$work/10n.txt" "cannot write '/proc/x.jsonl': No such file or directory"
fi
agent_flags=(--site lab --ap AP1 --model "$work/ap0-tx0.ckpt" --port "$port" --username ap1 --password-file "$work/ap1.pw")
for mix in "--replay $work/mpframes/AP1.pcap --listen 127.0.0.1:5599|--listen is the live UDP input" \
           "--rate 2|--rate is the speed of --replay" "--udp-port 5501|--udp-port picks a replayed pcap's frames" \
           "--feitcsi-args x|--feitcsi-args are sent to --feitcsi-server"; do
  set +e
  # shellcheck disable=SC2086
  "$csipos" agent "${agent_flags[@]}" ${mix%%|*} 2> "$work/10g.txt"; rc=$?
  set -e
  expect 2 "$work/10g.txt" "${mix#*|}"
done
udp=$(/usr/bin/python3 -c "import socket; s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(('127.0.0.1', 0)); print(s.getsockname()[1])")
timeout 20 "$csipos" agent "${agent_flags[@]}" --listen "127.0.0.1:$udp" --idle-exit 1 2> "$work/10h.txt" ||
  fail "an agent without frames did not end at --idle-exit: $(cat "$work/10h.txt")"
# The capture cut 30 bytes into its 101st record: 12 whole packets, one incomplete, and the cut said.
/usr/bin/python3 - "$work/mpframes/AP1.pcap" "$work/cut.pcap" <<'PY'
import struct, sys
b = open(sys.argv[1], "rb").read()
at = 24
for _ in range(100):
    at += 16 + struct.unpack_from("<I", b, at + 8)[0]
open(sys.argv[2], "wb").write(b[:at + 30])
PY
"$csipos" agent "${agent_flags[@]}" --model "$work/ap0-tx1.ckpt" --replay "$work/cut.pcap" --rate 0 2> "$work/10i.txt"
grep -q "100 frames, 12 packets (dropped: 1 incomplete (core, stream) group ([1-7] of 4 x 2 pairs)); 12 reports published" "$work/10i.txt" &&
  grep -q "; the capture ends in a truncated record (ignored)" "$work/10i.txt" || fail "a cut capture: $(cat "$work/10i.txt")"
# Every frame to another UDP port: the replay did nothing, exit 1, said why.
set +e
"$csipos" agent "${agent_flags[@]}" --model "$work/ap0-tx1.ckpt" --replay "$work/mpframes/AP1.pcap" --rate 0 --udp-port 5501 2> "$work/10j.txt"; rc=$?
set -e
grep -q "0 frames, 0 packets; .*; 480 packets of the capture not to UDP port 5501 (--udp-port)" "$work/10j.txt" ||
  fail "another port: $(cat "$work/10j.txt")"
expect 1 "$work/10j.txt" "agent AP1: '$work/mpframes/AP1.pcap' holds no CSI frame; 480 packets of the capture not to UDP port 5501 (--udp-port)"
# A directory where a record file belongs; an empty --positions-out.
mkdir -p "$work/adir"
for input in "--follow $work/adir" "--replay $work/adir --rate 0"; do
  set +e
  # shellcheck disable=SC2086
  "$csipos" agent --format feitcsi --site lab --ap AP1 --model "$work/ap0-tx0.ckpt" --port "$port" --idle-exit 1 $input 2> "$work/10o.txt"
  rc=$?
  set -e
  expect 1 "$work/10o.txt" "cannot read '$work/adir': it is a directory; give the record file"
done
set +e
"$csipos" fusion-service --site lab --port "$port" --positions-out "" 2> "$work/10p.txt"; rc=$?
set -e
expect 2 "$work/10p.txt" "--positions-out: an output file name is empty"
# A replay's start on the next whole 2 s is no idleness: --idle-exit 1 still replays everything.
for try in 1 2 3; do
  "$csipos" agent "${agent_flags[@]}" --model "$work/ap0-tx1.ckpt" --replay "$work/mpframes/AP1.pcap" --rate 100 --idle-exit 1 \
    2> "$work/10l.txt"
  grep -q "60 reports published" "$work/10l.txt" || fail "--idle-exit 1 with a replay (try $try): $(cat "$work/10l.txt")"
done
# Two services of one client id: the broker hands the session back and forth, about once a second
# (an outage is not idleness: neither ends at --idle-exit). Said, and once, not every second.
for s in a b; do
  "$csipos" fusion-service --site lab --port "$port" --username fusion --password-file "$work/fusion.pw" --client-id twin 2> "$work/10k-$s.txt" &
  pids+=("$!")
  sleep 0.3
done
sleep 8
kill -TERM "${pids[-1]}" "${pids[-2]}"
wait "${pids[-1]}" "${pids[-2]}" || true
grep -q "the broker closes it each time soon after it opens: is another client connected as 'twin'? Each instance needs its own --client-id" \
  "$work/10k-a.txt" "$work/10k-b.txt" || fail "a client id taken over: $(cat "$work/10k-a.txt" "$work/10k-b.txt")"
[[ $(grep -c "another client connected as" "$work/10k-a.txt") -eq 1 ]] || fail "the takeover was said more than once: $(cat "$work/10k-a.txt")"
# SIGHUP (its terminal closed) stops the service as SIGTERM does: what was fused is published and
# written, the counters printed, exit 0.
"$csipos" fusion-service --site lab --aps AP1 --port "$port" --username fusion --password-file "$work/fusion.pw" --no-track \
  --positions-out "$work/hup.jsonl" 2> "$work/hup.txt" &
pids+=("$!")
for ((i = 0; i < 300; i++)); do grep -q "listening on" "$work/hup.txt" && break; sleep 0.1; done
"$csipos" agent "${agent_flags[@]}" --model "$work/ap0-tx1.ckpt" --replay "$work/mpframes/AP1.pcap" --rate 0 2> "$work/hup-agent.txt" ||
  fail "agent: $(cat "$work/hup-agent.txt")"
sleep 1  # the last packet fused once its --wait passed
kill -HUP "${pids[-1]}"
wait "${pids[-1]}" || fail "SIGHUP: the service exited $?: $(cat "$work/hup.txt")"
grep -q "60 positions published" "$work/hup.txt" && [[ $(wc -l < "$work/hup.jsonl") -eq 60 ]] ||
  fail "SIGHUP: $(cat "$work/hup.txt")"
echo "live_hardening: ok"
