#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The live central processor end to end on loopback: mosquitto with users and ACLs on
# a free port; two APs' reports (from real `csipos predict` maps) published over MQTT; `csipos
# fusion-service` fuses them into the positions `csipos fuse` computes offline from the same
# maps. Also: an unauthenticated client and an AP writing another AP's topic are refused, and 20
# kinds of malformed payload are counted while the service keeps serving.
set -euo pipefail
csipos=$1
here=$(cd "$(dirname "$0")" && pwd)
fail() { echo "FAIL: $*" >&2; exit 1; }
source "$here/mosquitto_support.sh"
for tool in mosquitto mosquitto_passwd mosquitto_pub; do
  command -v "$tool" >/dev/null || { echo "skipped: '$tool' is not installed (scripts/setup.sh installs mosquitto)"; exit 77; }
done
/usr/bin/python3 -c "import paho.mqtt.client" 2>/dev/null || { echo "skipped: python3-paho-mqtt is not installed"; exit 77; }
work=$(mktemp -d)
broker=
service=
cleanup() {
  [[ -n $service ]] && kill "$service" 2>/dev/null || true
  [[ -n $broker ]] && kill "$broker" 2>/dev/null || true
  wait 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT

# Two APs' maps of the same 50 test rows.
"$csipos" simulate --scenario livingroom-multipoint --out "$work/mp" --train 300 --test 50 >/dev/null 2>&1
for b in 0 1; do
  "$csipos" train --train "$work/mp/train.h5" --out "$work/ap$b.ckpt" --ap $b --tx 0 --quiet \
    --hidden 32 32 16 16 16 --epochs 2 --batch 32 --grid 6 --threads 2 >/dev/null 2>&1
  "$csipos" predict --model "$work/ap$b.ckpt" --in "$work/mp/test.h5" --out "$work/ap$b.h5" >/dev/null
done
for m in gauss gauss-full prob; do
  "$csipos" fuse --method $m --pred "$work/ap0.h5" --pred "$work/ap1.h5" --out "$work/fused-$m.h5" >/dev/null
done

# The broker: users, ACLs (an AP writes only its own reports; the service reads reports and
# writes positions), persistence, a free loopback port.
write_lab_users "$work"
start_mosquitto "$work" "allow_anonymous false" "password_file $work/passwd" "acl_file $work/acl" \
  "persistence true" "persistence_location $work/" || fail "no broker"

# An unauthenticated client is refused.
set +e
timeout 10 mosquitto_pub -h 127.0.0.1 -p "$port" -t csipos/v1/lab/reports/AP1/x -m hi -q 1 2> "$work/anon.txt"; rc=$?
set -e
[[ $rc -ne 0 ]] || fail "an unauthenticated client could publish"
set +e
"$csipos" fusion-service --site lab --port "$port" --username fusion --password-file "$work/ap1.pw" --idle-exit 1 \
  2> "$work/badpw.txt"; rc=$?
set -e
[[ $rc -eq 1 ]] && grep -q "mqtt 127.0.0.1:$port: not authorised" "$work/badpw.txt" || fail "wrong password: rc $rc, $(cat "$work/badpw.txt")"

# The service, without tracking: its positions must be csipos fuse's.
cat > "$work/publish.py" <<'PY'
import sys, time
import h5py, numpy as np
import paho.mqtt.client as mqtt
from live_reports import encode_report, map_covariance
w, port = sys.argv[1], int(sys.argv[2])
device = "02:00:00:00:00:01"

def client(user):
    c = mqtt.Client(client_id=f"test-{user}", protocol=mqtt.MQTTv5)
    c.username_pw_set(user, f"pw-{user}")
    c.connect("127.0.0.1", port)
    c.loop_start()
    return c

pubs = {ap: client(ap.lower()) for ap in ("AP1", "AP2")}
infos = []
for b, ap in enumerate(("AP1", "AP2")):
    with h5py.File(f"{w}/ap{b}.h5") as f:
        mu, var, maps, grid, rows = (f["positions_est"][:], f["variance"][:], f["probmaps"][:], f["grid_points"][:],
                                     f["source_row"][:])
    for i in range(len(rows)):
        cov = map_covariance(maps[i], grid)
        np.fill_diagonal(cov, var[i])   # the per-axis variances as csipos computed them
        payload = encode_report("lab", ap, device, 1000.0 + 0.01 * int(rows[i]), int(rows[i]), 7, [(0, mu[i], cov)])
        infos.append(pubs[ap].publish(f"csipos/v1/lab/reports/{ap}/{device}", payload, qos=1))
# AP1 writing AP2's topic: the broker refuses it (ACL), so the service never sees it.
good = encode_report("lab", "AP2", "intruder", 2000.0, 1, 7, [(0, [1.0, 1.0], np.eye(2))])
infos.append(pubs["AP1"].publish(f"csipos/v1/lab/reports/AP2/intruder", good, qos=1))
# 20 kinds of malformed payload on AP1's own topic: counted by the service, never fatal.
base = bytearray(encode_report("lab", "AP1", "bad", 3000.0, 5, 7, [(0, [1.0, 2.0], np.eye(2) * 0.01)]))
def damaged(k):
    b = bytearray(base)
    if k == 0: return b""
    if k == 1: return b"{\"x\": 1}"
    if k == 2: b[3] = 3; return bytes(b)
    if k == 3: return bytes(b[:10])
    if k == 4: return bytes(b) + b"\0"
    if k == 5: b[4] = 4; return bytes(b)
    if k == 6: b[5] = 0; return bytes(b)
    if k == 7: b[5] = 9; return bytes(b)
    if k == 8: b[6] = 4; return bytes(b)
    if k == 9: b[8:16] = np.float64(np.nan).tobytes(); return bytes(b)
    if k == 10: b[8:16] = np.float64(-1).tobytes(); return bytes(b)
    if k == 11: b[16:20] = (5000).to_bytes(4, "little"); return bytes(b)
    if k == 12: b[37 + 2] = ord("/"); return bytes(b)
    if k == 13: return encode_report("lab", "AP1", "bad", 3000.0, 5, 7, [(0, [np.inf, 2.0], np.eye(2))])
    if k == 14: return encode_report("lab", "AP1", "bad", 3000.0, 5, 7, [(0, [1.0, 2.0], -np.eye(2))])
    if k == 15: return encode_report("lab", "AP1", "bad", 3000.0, 5, 7, [(0, [1.0, 2.0], [[1, 2], [2, 1]])])
    if k == 16: return encode_report("lab", "AP1", "bad", 3000.0, 5, 7, [(0, [1.0, 2.0], np.eye(2)), (0, [1.0, 2.0], np.eye(2))])
    if k == 17: return encode_report("lab", "AP1", "bad", 3000.0, 5, 7, [(0, [1.0, 2.0], np.eye(2))], maps=[np.full(4, 0.5)])
    if k == 18: return encode_report("other", "AP1", "bad", 3000.0, 5, 7, [(0, [1.0, 2.0], np.eye(2))])
    if k == 19: return encode_report("lab", "AP1", "someone-else", 3000.0, 5, 7, [(0, [1.0, 2.0], np.eye(2))])
for k in range(20):
    infos.append(pubs["AP1"].publish(f"csipos/v1/lab/reports/AP1/bad", damaged(k), qos=1))
for i in infos:
    i.wait_for_publish(10)
for c in pubs.values():
    c.loop_stop(); c.disconnect()
PY
start_service() {  # extra options...; waits until it listens
  # The last run's log goes first: its "listening on" would otherwise pass the wait below before
  # the new service's redirection has emptied the file.
  rm -f "$work/service.txt"
  "$csipos" fusion-service --site lab --port "$port" --username fusion --password-file "$work/fusion.pw" \
    --aps AP1 AP2 --wait 2 --idle-exit 3 "$@" 2> "$work/service.txt" &
  service=$!
  for ((i = 0; i < 300; i++)); do grep -q "listening on" "$work/service.txt" 2>/dev/null && break; sleep 0.1; done  # 30 s: CI runs tests side by side
  grep -q "listening on" "$work/service.txt" || fail "service did not start: $(cat "$work/service.txt")"
}
start_service --no-track --positions-out "$work/positions.jsonl"
PYTHONPATH="$here" /usr/bin/python3 "$work/publish.py" "$work" "$port"

wait "$service" || fail "service exited with $?: $(cat "$work/service.txt")"
service=
grep -q "100 reports decoded, 20 rejected" "$work/service.txt" || fail "counts: $(cat "$work/service.txt")"
for why in "not a csipos report: 2" "unsupported version: 1" "truncated: 1" "trailing bytes: 1" "dims not 2 or 3: 1" \
    "TX count not 1..8: 2" "unknown flags: 1" "time not finite and >= 0: 2" "sequence beyond 4095: 1" "invalid site name: 1" \
    "mean not finite: 1" "covariance not positive semi-definite: 2" "TX index repeated: 1" "map does not sum to 1: 1" \
    "site differs from the topic's: 1" "device differs from the topic's: 1"; do
  grep -q "$why" "$work/service.txt" || fail "reason '$why' not counted: $(cat "$work/service.txt")"
done
grep -q "50 packets (50 with every AP, 0 missing some)" "$work/service.txt" || fail "sets: $(cat "$work/service.txt")"
grep -q "50 positions published" "$work/service.txt" || fail "published: $(cat "$work/service.txt")"
/usr/bin/python3 - "$work" <<'PY'
import json, sys
import h5py, numpy as np
w = sys.argv[1]
pos = [json.loads(l) for l in open(f"{w}/positions.jsonl")]
assert len(pos) == 50, len(pos)
with h5py.File(f"{w}/fused-gauss.h5") as f:
    ref = dict(zip(f["source_row"][:].tolist(), f["positions_est"][:]))
got = {p["sequence"]: np.array(p["position"]) for p in pos}
err = max(np.abs(got[r] - ref[r]).max() for r in ref)
assert err < 1e-9, f"live positions differ from csipos fuse by {err}"
assert all(p["aps"] == ["AP1", "AP2"] and p["maps"] == 2 and not p["tracked"] for p in pos)
print(f"live fusion equals csipos fuse (gauss) to {err:.1e} on 50 packets")
PY

# Full-covariance conflation with the tracker: "fused" is csipos fuse's, "position" the track's.
start_service --method gauss-full --positions-out "$work/tracked.jsonl"
PYTHONPATH="$here" /usr/bin/python3 "$work/publish.py" "$work" "$port"
wait "$service" || fail "service exited with $?: $(cat "$work/service.txt")"
service=
/usr/bin/python3 - "$work" <<'PY'
import json, sys
import h5py, numpy as np
w = sys.argv[1]
pos = [json.loads(l) for l in open(f"{w}/tracked.jsonl")]
assert len(pos) == 50, len(pos)
with h5py.File(f"{w}/fused-gauss-full.h5") as f:
    ref = dict(zip(f["source_row"][:].tolist(), f["positions_est"][:]))
err = max(np.abs(np.array(p["fused"]) - ref[p["sequence"]]).max() for p in pos)
assert err < 1e-9, f"live gauss-full differs from csipos fuse by {err}"
assert not pos[0]["tracked"] and all(p["tracked"] for p in pos[1:]), "every fix after the first continues the track"
assert any(np.abs(np.array(p["position"]) - p["fused"]).max() > 1e-6 for p in pos[1:]), "the tracker changed nothing"
print(f"live gauss-full equals csipos fuse to {err:.1e}; tracked 49 of 50 fixes")
PY
cat "$work/service.txt"

# The rules on the maps themselves (reports with maps): probability conflation, and NN fusion
# with the layer csipos fuse --method nn --save-weights trained offline; each equals csipos fuse.
for b in 0 1; do
  "$csipos" predict --model "$work/ap$b.ckpt" --in "$work/mp/train.h5" --out "$work/ap$b-train.h5" >/dev/null
done
"$csipos" fuse --method nn --pred "$work/ap0.h5" --pred "$work/ap1.h5" --fit-pred "$work/ap0-train.h5" --fit-pred "$work/ap1-train.h5" \
  --fit-truth "$work/mp/train.h5" --epochs 5 --save-weights "$work/nn.h5" --out "$work/fused-nn.h5" > "$work/fuse-nn.txt"
grep -q "wrote the layer (2 maps: AP 'AP1', TX 0; AP 'AP2', TX 0)" "$work/fuse-nn.txt" || fail "fuse --save-weights: $(cat "$work/fuse-nn.txt")"
# The layer's maps follow --fit-pred: the --pred files in another order, or no held-out rows for
# its covariance, are refused before anything is written.
set +e
"$csipos" fuse --method nn --pred "$work/ap1.h5" --pred "$work/ap0.h5" --fit-pred "$work/ap0-train.h5" --fit-pred "$work/ap1-train.h5" \
  --fit-truth "$work/mp/train.h5" --epochs 1 --save-weights "$work/bad-nn.h5" --out "$work/bad-nn-fused.h5" 2> "$work/nn-order.txt"; rc1=$?
"$csipos" fuse --method nn --pred "$work/ap0.h5" --pred "$work/ap1.h5" --fit-pred "$work/ap0-train.h5" --fit-pred "$work/ap1-train.h5" \
  --fit-truth "$work/mp/train.h5" --val-fraction 0 --save-weights "$work/bad-nn.h5" --out "$work/bad-nn-fused.h5" 2> "$work/nn-val.txt"; rc2=$?
set -e
[[ $rc1 -ne 0 && $rc2 -ne 0 && ! -e $work/bad-nn.h5 && ! -e $work/bad-nn-fused.h5 ]] &&
  grep -q "fit-pred '.*ap0-train.h5' is AP 'AP1', TX 0, its --pred '.*ap1.h5' AP 'AP2', TX 0: give both lists in one order" "$work/nn-order.txt" &&
  grep -q "needs held-out rows" "$work/nn-val.txt" || fail "bad --save-weights: $rc1 $rc2 $(cat "$work/nn-order.txt" "$work/nn-val.txt")"
cat > "$work/publish_maps.py" <<'PY'
# Each test row's maps from both APs as reports; with "partial", one more packet (4000) from AP1 only;
# without, two from AP1 the service must refuse: maps on another grid, and an agent of report version 1.
import sys
import h5py, numpy as np
import paho.mqtt.client as mqtt
from live_reports import encode_report, grid_fingerprint, map_covariance
w, port, partial = sys.argv[1], int(sys.argv[2]), len(sys.argv) > 3
infos, pubs = [], {}
for b, ap in enumerate(("AP1", "AP2")):
    c = mqtt.Client(client_id=f"maps-{ap}", protocol=mqtt.MQTTv5)
    c.username_pw_set(ap.lower(), f"pw-{ap.lower()}")
    c.connect("127.0.0.1", port)
    c.loop_start()
    pubs[ap] = c
    with h5py.File(f"{w}/ap{b}.h5") as f:
        mu, maps, grid, rows = f["positions_est"][:], f["probmaps"][:], f["grid_points"][:], f["source_row"][:]
    packets = [(i, int(rows[i])) for i in range(len(rows))] + ([(0, 4000)] if partial and b == 0 else [])
    gid = grid_fingerprint(grid)
    for i, seq in packets:
        payload = encode_report("lab", ap, "dev", 1000.0 + 0.01 * seq, seq, 7,
                                [(0, mu[i], map_covariance(maps[i], grid))], maps=[maps[i]], grid_id=gid)
        infos.append(c.publish(f"csipos/v1/lab/reports/{ap}/dev", payload, qos=1))
    if not partial and b == 0:
        for seq, kw in ((4001, {"grid_id": grid_fingerprint(grid + 0.1)}), (4002, {"version": 1})):
            payload = encode_report("lab", ap, "dev", 1000.0 + 0.01 * seq, seq, 7,
                                    [(0, mu[0], map_covariance(maps[0], grid))], maps=[maps[0]], **kw)
            infos.append(c.publish(f"csipos/v1/lab/reports/{ap}/dev", payload, qos=1))
for i in infos:
    i.wait_for_publish(10)
for c in pubs.values():
    c.loop_stop(); c.disconnect()
PY
for m in prob nn; do
  rule=(--method prob --grid-from "$work/mp/train.h5" --grid 6)
  [[ $m == nn ]] && rule=(--method nn --nn-weights "$work/nn.h5")
  "$csipos" fusion-service --site lab --port "$port" --username fusion --password-file "$work/fusion.pw" --aps AP1 AP2 \
    "${rule[@]}" --no-track --idle-exit 10 --wait 1 --client-id "fusion-$m" --positions-out "$work/$m.jsonl" 2> "$work/$m.txt" &
  service=$!
  for ((i = 0; i < 300; i++)); do grep -q "listening on" "$work/$m.txt" && break; sleep 0.1; done
  grep -q "listening on" "$work/$m.txt" || fail "the $m service did not start: $(cat "$work/$m.txt")"
  PYTHONPATH="$here" /usr/bin/python3 "$work/publish_maps.py" "$work" "$port" ${m/prob/}
  kill -TERM "$service"
  wait "$service" || fail "the $m service failed: $(cat "$work/$m.txt")"
  service=
done
grep -q "1 packets averaged (NN fusion lacked one of its maps)" "$work/nn.txt" || fail "nn: $(cat "$work/nn.txt")"
grep -q "fusion-service: prob fusion on the maps' grid of 36 points (grid id [0-9a-f]\{16\}, from '.*train.h5' and the --grid options)" "$work/prob.txt" &&
  grep -q "fusion-service: rejected 1 report(s) so far: maps on another grid than the service.s" "$work/prob.txt" &&
  grep -q "rejected (maps on another grid than the service's: 1, maps without a grid id (an agent before report version 2): 1)" "$work/prob.txt" ||
  fail "the prob service's grid check: $(cat "$work/prob.txt")"
/usr/bin/python3 - "$work" <<'PY'
import json, sys
import h5py, numpy as np
w = sys.argv[1]
for m, tol in (("prob", 1e-6), ("nn", 0.0)):
    pos = {p["sequence"]: p for p in map(json.loads, open(f"{w}/{m}.jsonl"))}
    with h5py.File(f"{w}/fused-{m}.h5") as f:
        ref = dict(zip(f["source_row"][:].tolist(), f["positions_est"][:]))
    assert len(pos) == 50 + (m == "nn"), len(pos)
    err = max(np.abs(np.array(pos[s]["position"]) - ref[s]).max() for s in ref)
    assert err <= tol, f"live {m} differs from csipos fuse --method {m} by {err}"
    assert {pos[s]["rule"] for s in ref} == {m}
    print(f"live {m} of the maps equals csipos fuse --method {m} to {err:.1e} on 50 packets")
with h5py.File(f"{w}/nn.h5") as f:
    cov = f["residual_covariance"][:]
with h5py.File(f"{w}/ap0.h5") as f:
    ap1_alone = f["positions_est"][0]
p = pos[4000]
assert p["rule"] == "avg" and p["aps"] == ["AP1"] and p["missing_aps"] == ["AP2"], p
assert np.abs(np.array(p["position"]) - ap1_alone).max() < 1e-12, (p, ap1_alone)
assert np.allclose(np.array(pos[next(iter(ref))]["covariance"]).reshape(2, 2), cov, rtol=0, atol=0), "nn covariance is not the layer's"
print("nn: a packet AP2 missed was averaged from AP1's map and said so; fixes carry the layer's held-out error covariance")
PY
set +e
"$csipos" fusion-service --site lab --method nn 2> "$work/nn-bad.txt"; rc1=$?
"$csipos" fusion-service --site lab --method nn --nn-weights "$work/ap0.h5" 2>> "$work/nn-bad.txt"; rc2=$?
set -e
[[ $rc1 -ne 0 && $rc2 -ne 0 ]] && grep -q "needs --nn-weights" "$work/nn-bad.txt" && grep -q "ap0.h5': not a csipos NN fusion weights file" "$work/nn-bad.txt" ||
  fail "bad nn options: $rc1 $rc2 $(cat "$work/nn-bad.txt")"
# A floor of another room than the layer's (its grid lies outside the floor): refused before
# the broker; an --aps name the floor lacks is noted.
"$csipos" simulate --scenario lab-los --out "$work/lab" --train 5 --test 5 >/dev/null 2>&1
set +e
"$csipos" fusion-service --site lab --method nn --nn-weights "$work/nn.h5" --floor "$work/lab/train.h5" 2> "$work/nn-floor.txt"; rc1=$?
"$csipos" fusion-service --site lab --aps AP1 AP9 --floor "$work/mp/train.h5" --port 1 --connect-timeout 0.5 2> "$work/aps-floor.txt"; rc2=$?
set -e
[[ $rc1 -eq 1 ]] && grep -q "is another room than the NN fusion layer '$work/nn.h5' (fitted on '$work/mp/train.h5'; its grid point" "$work/nn-floor.txt" ||
  fail "a floor of another room than the layer's: $rc1 $(cat "$work/nn-floor.txt")"
grep -q "note: --floor '$work/mp/train.h5' has no AP 'AP9' (of --aps; it has AP1, AP2)" "$work/aps-floor.txt" ||
  fail "an --aps name the floor lacks: $(cat "$work/aps-floor.txt")"

# Scale-out: two instances (--partition 0/2, 1/2) split the devices between them; together they
# publish exactly what one instance does, beside them on the same reports. Each packet waits for
# both APs (--wait 5: a loaded machine may deliver the second report after the default 50 ms, and
# a set fused from one AP in one instance and from both in another differs).
parts=()
for k in 0 1 all; do
  extra=()
  [[ $k != all ]] && extra=(--partition "$k/2")
  "$csipos" fusion-service --site lab --port "$port" --username fusion --password-file "$work/fusion.pw" --aps AP1 AP2 \
    --no-track --wait 5 --idle-exit 10 --client-id "fusion-$k" --positions-out "$work/part-$k.jsonl" "${extra[@]}" 2> "$work/part-$k.txt" &
  parts+=($!)
done
for k in 0 1 all; do
  for ((i = 0; i < 300; i++)); do grep -q "listening on" "$work/part-$k.txt" && break; sleep 0.1; done
  grep -q "listening on" "$work/part-$k.txt" || fail "instance $k did not start: $(cat "$work/part-$k.txt")"
done
PYTHONPATH="$here" /usr/bin/python3 - "$port" <<'PY'
import sys
import numpy as np
import paho.mqtt.client as mqtt
from live_reports import encode_report
rng = np.random.default_rng(3)
pubs = {}
for ap in ("AP1", "AP2"):
    c = mqtt.Client(client_id=f"part-{ap}", protocol=mqtt.MQTTv5)
    c.username_pw_set(ap.lower(), f"pw-{ap.lower()}")
    c.connect("127.0.0.1", int(sys.argv[1]))
    c.loop_start()
    pubs[ap] = c
infos = []
for s in range(5):
    for d in range(20):
        device = f"02:00:00:00:01:{d:02x}"
        for ap in ("AP1", "AP2"):
            est = [(0, rng.uniform(0, 5, 2), np.diag(rng.uniform(0.01, 0.1, 2)))]
            infos.append(pubs[ap].publish(f"csipos/v1/lab/reports/{ap}/{device}", encode_report("lab", ap, device, 10.0 + s, s, 7, est), qos=1))
for i in infos:
    i.wait_for_publish(10)
for c in pubs.values():
    c.loop_stop(); c.disconnect()
PY
for p in "${parts[@]}"; do wait "$p" || fail "a partitioned service failed: $(cat "$work"/part-*.txt)"; done
/usr/bin/python3 - "$work" <<'PY'
import json, sys
w = sys.argv[1]
load = lambda k: {(p["device"], p["sequence"]): p["position"] for p in map(json.loads, open(f"{w}/part-{k}.jsonl"))}
a, b, one = load(0), load(1), load("all")
devices = lambda part: {d for d, _ in part}
assert len(one) == 100 and devices(a) and devices(b), (len(one), len(a), len(b))
assert not devices(a) & devices(b), "a device fused by both instances"
assert {**a, **b} == one, "the two instances together differ from one"
print(f"scale-out: partitions 0/2 and 1/2 fused {len(devices(a))} and {len(devices(b))} of 20 devices, together what one instance did")
PY
grep -q "reports of other partitions' devices" "$work/part-0.txt" || fail "$(cat "$work/part-0.txt")"
# A closed stderr (the log's reader went away: `2>&1 | head`, a collector restarting) loses log
# lines, not the process: the service and an agent run to their end and exit 0.
"$csipos" export-nexmon --in "$work/mp/test.h5" --out-dir "$work/closed-frames" >/dev/null
set +e
"$csipos" fusion-service --site lab --port "$port" --username fusion --password-file "$work/fusion.pw" --client-id closed \
  --idle-exit 1 2>&1 | head -c 10 >/dev/null
rc_service=${PIPESTATUS[0]}
"$csipos" agent --site lab --ap AP1 --model "$work/ap0.ckpt" --replay "$work/closed-frames/AP1.pcap" --rate 0 --port "$port" \
  --username ap1 --password-file "$work/ap1.pw" 2>&1 | head -c 10 >/dev/null
rc_agent=${PIPESTATUS[0]}
set -e
[[ $rc_service -eq 0 && $rc_agent -eq 0 ]] || fail "with stderr closed: the service exited $rc_service, the agent $rc_agent"
# A persistent session: reports published while the service was away reach it when it is back -
# the broker delivers them as soon as it reconnects, before it subscribes again.
svc=("$csipos" fusion-service --site lab --port "$port" --username fusion --password-file "$work/fusion.pw" --aps AP1 AP2
     --no-track --client-id fusion-persistent)
"${svc[@]}" --idle-exit 0.3 2> "$work/persist-1.txt" || fail "persistent session: $(cat "$work/persist-1.txt")"
PYTHONPATH="$here" /usr/bin/python3 - "$port" <<'PY'
import sys
import numpy as np
import paho.mqtt.client as mqtt
from live_reports import encode_report
infos, clients = [], []
for ap in ("AP1", "AP2"):
    c = mqtt.Client(client_id=f"persist-{ap}", protocol=mqtt.MQTTv5)
    c.username_pw_set(ap.lower(), f"pw-{ap.lower()}")
    c.connect("127.0.0.1", int(sys.argv[1]))
    c.loop_start()
    clients.append(c)
    for s in range(20):
        est = [(0, np.array([1.0, 2.0]), np.diag([0.01, 0.02]))]
        infos.append(c.publish(f"csipos/v1/lab/reports/{ap}/02:00:00:00:02:01", encode_report("lab", ap, "02:00:00:00:02:01", 10.0 + s, s, 7, est), qos=1))
for i in infos:
    i.wait_for_publish(10)
for c in clients:
    c.loop_stop(); c.disconnect()
PY
"${svc[@]}" --idle-exit 1 2> "$work/persist-2.txt" || fail "persistent session: $(cat "$work/persist-2.txt")"
grep -q "40 reports decoded, 0 rejected; 20 packets (20 with every AP" "$work/persist-2.txt" ||
  fail "reports queued for a persistent session were lost: $(cat "$work/persist-2.txt")"
# TLS: a broker with a certificate signed by a test CA; two `csipos agent`s (replaying the test
# rows as Nexmon frames, sending their maps) and the service (probability conflation of the maps)
# connect with --tls-ca; a client trusting another CA is refused with the reason.
if command -v openssl >/dev/null; then
  t=$work/tls
  mkdir -p "$t"
  for ca in ca other; do
    openssl req -x509 -newkey rsa:2048 -nodes -days 2 -subj "/CN=csipos test $ca" -keyout "$t/$ca.key" -out "$t/$ca.crt" 2>/dev/null
  done
  openssl req -newkey rsa:2048 -nodes -subj "/CN=127.0.0.1" -keyout "$t/server.key" -out "$t/server.csr" 2>/dev/null
  printf 'subjectAltName=IP:127.0.0.1\n' > "$t/san.cnf"
  openssl x509 -req -in "$t/server.csr" -CA "$t/ca.crt" -CAkey "$t/ca.key" -CAcreateserial -days 2 -extfile "$t/san.cnf" \
    -out "$t/server.crt" 2>/dev/null
  kill "$broker" && wait "$broker" 2>/dev/null || true
  start_mosquitto "$t" "allow_anonymous true" "cafile $t/ca.crt" "certfile $t/server.crt" "keyfile $t/server.key" || fail "no TLS broker"
  set +e
  # A failed handshake is final: said at once, not retried for --connect-timeout (here 10 min).
  # With a user name libmosquitto shakes hands on its network thread, without one in connect().
  printf 'secret\n' > "$t/any.pw"
  chmod 600 "$t/any.pw"
  timeout 60 "$csipos" fusion-service --site lab --port "$port" --tls-ca "$t/other.crt" --username any --password-file "$t/any.pw" \
    --connect-timeout 600 --idle-exit 1 2> "$t/wrong-ca-user.txt"; rc=$?
  # On a loaded machine the connect call may see the failure first: libmosquitto's words, with
  # OpenSSL's reason.
  [[ $rc -eq 1 ]] && grep -Eq "mqtt 127.0.0.1:$port: (the TLS handshake failed|A TLS error occurred).*certificate verify failed" "$t/wrong-ca-user.txt" ||
    fail "a client with a user name trusting another CA: rc $rc, $(cat "$t/wrong-ca-user.txt")"
  timeout 60 "$csipos" fusion-service --site lab --port "$port" --tls-ca "$t/other.crt" --connect-timeout 600 --idle-exit 1 \
    2> "$t/wrong-ca.txt"; rc=$?
  set -e
  # The reason is OpenSSL's when libmosquitto logged it in time, else libmosquitto's own.
  [[ $rc -eq 1 ]] && grep -Eq "mqtt 127.0.0.1:$port: .*(the TLS handshake failed: .*certificate verify failed|TLS error)" "$t/wrong-ca.txt" ||
    fail "a client trusting another CA: rc $rc, $(cat "$t/wrong-ca.txt")"
  "$csipos" export-nexmon --in "$work/mp/test.h5" --out-dir "$t/frames" >/dev/null
  "$csipos" fusion-service --site lab --port "$port" --tls-ca "$t/ca.crt" --aps AP1 AP2 --wait 10 --no-track --idle-exit 15 \
    --method prob --grid-from "$work/mp/train.h5" --grid 6 \
    --positions-out "$t/positions.jsonl" 2> "$t/service.txt" &
  service=$!
  for ((i = 0; i < 300; i++)); do grep -q "listening on" "$t/service.txt" && break; sleep 0.1; done
  agents=()
  for b in 0 1; do
    "$csipos" agent --site lab --ap "AP$((b + 1))" --model "$work/ap$b.ckpt" --replay "$t/frames/AP$((b + 1)).pcap" --rate 0 --maps \
      --port "$port" --tls-ca "$t/ca.crt" 2> "$t/agent$b.txt" &
    agents+=($!)
  done
  for b in 0 1; do wait "${agents[$b]}" || fail "agent over TLS: $(cat "$t/agent$b.txt")"; done
  wait "$service" || fail "service over TLS: $(cat "$t/service.txt")"
  service=
  n=$(wc -l < "$t/positions.jsonl")
  [[ $n -eq 50 ]] && grep -q "50 packets (50 with every AP" "$t/service.txt" ||
    fail "over TLS: $n positions of 50: $(cat "$t"/agent*.txt "$t/service.txt")"
  echo "TLS: 2 agents (with maps) -> broker -> service (prob), 50 of 50 positions; a client trusting another CA refused: $(tail -1 "$t/wrong-ca.txt")"
else
  echo "TLS part skipped: openssl is not installed"
fi
echo "PASS"
