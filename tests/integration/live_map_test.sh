#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The live map page: `csipos fusion-service --http` on a free loopback port, two
# devices' reports published over MQTT while headless Chromium opens the page. Checks: the page
# and /site serve what they should, /events streams the published positions, the rendered page
# counts both devices, and its screenshot shows both devices' colours, the APs and the floor; slow
# or hostile clients (slow headers, many ranges, bodies) do not keep the page from anyone else.
# The screenshot is kept as live_map.png in the working directory (the build's test folder).
set -euo pipefail
csipos=$1
here=$(cd "$(dirname "$0")" && pwd)
fail() { echo "FAIL: $*" >&2; exit 1; }
source "$here/mosquitto_support.sh"
command -v mosquitto >/dev/null || { echo "skipped: mosquitto is not installed (scripts/setup.sh installs it)"; exit 77; }
command -v chromium >/dev/null || { echo "skipped: chromium is not installed (scripts/setup.sh installs it)"; exit 77; }
py=/usr/bin/python3
$py -c "import paho.mqtt.client" 2>/dev/null || { echo "skipped: python3-paho-mqtt is not installed"; exit 77; }
work=$(mktemp -d)
broker=
pids=()
trap stop_everything EXIT

# Bad --http values are usage errors naming the flag.
set +e
"$csipos" fusion-service --site lab --http nonsense 2> "$work/bad.txt"; rc=$?
set -e
[[ $rc -eq 2 ]] && grep -q "\-\-http 'nonsense': must be HOST:PORT" "$work/bad.txt" || fail "bad --http: rc $rc, $(cat "$work/bad.txt")"

"$csipos" simulate --scenario livingroom-multipoint --out "$work/mp" --train 10 --test 10 >/dev/null 2>&1
start_mosquitto "$work" "allow_anonymous true" || fail "no broker"
# The rule's calibration (as csipos fuse --save-calibration writes it) for the four networks the
# publisher's reports come from: covariance x 2, the calibrated 95 % ellipse 5 x the raw one's,
# so 2.5 x the calibrated covariance's Gaussian one.
cat > "$work/calibration.json" <<'JSON'
{"format": "csipos-fusion-calibration", "version": 1, "rule": "gauss", "temperature": 1.0, "inputs_calibrated": true,
 "receivers": [{"ap": "AP1", "tx": "0"}, {"ap": "AP1", "tx": "1"}, {"ap": "AP2", "tx": "0"}, {"ap": "AP2", "tx": "1"}],
 "source": "train.h5", "source_fingerprint": "-",
 "calibration": {"variance_scale": 2.0, "level_scales": [1.0, 3.0, 5.0], "num_rows": 100, "raw_covered": [0.3, 0.6, 0.7],
                 "gaussian_covered": [0.5, 0.85, 0.9], "calibrated_covered": [0.5, 0.9, 0.95]}}
JSON
# A calibration of another rule is refused before anything starts.
set +e
"$csipos" fusion-service --site lab --port "$port" --method avg --calibration "$work/calibration.json" 2> "$work/bad.txt"; rc=$?
set -e
[[ $rc -eq 2 ]] && grep -q "is of Gaussian conflation (gauss); this service fuses with averaging" "$work/bad.txt" ||
  fail "a calibration of another rule: rc $rc, $(cat "$work/bad.txt")"
# --wait 1: on a loaded machine an AP's report can come later than the default 50 ms, and this test
# checks the page, not the alignment (every fix from both APs). --no-track: the page shows the
# calibrated fixes themselves.
"$csipos" fusion-service --site lab --port "$port" --aps AP1 AP2 --wait 1 --http 127.0.0.1:0 --floor "$work/mp/test.h5" --idle-exit 20 \
  --no-track --calibration "$work/calibration.json" 2> "$work/service.txt" &
service=$!
pids+=("$service")
for ((i = 0; i < 300; i++)); do grep -q "live map on" "$work/service.txt" && break; sleep 0.1; done
url=$(grep -o "http://127.0.0.1:[0-9]*/" "$work/service.txt") || fail "no map page: $(cat "$work/service.txt")"

# Two devices on circles, both APs, 25 packets/s each until the test ends.
PYTHONPATH=$here $py - "$port" > "$work/publisher.txt" 2>&1 <<'PY' &
import math, sys, time
import numpy as np
import paho.mqtt.client as mqtt
from live_reports import encode_report
c = mqtt.Client(client_id="publisher")
c.connect("127.0.0.1", int(sys.argv[1]))
c.loop_start()
for k in range(1500):  # 60 s at most: stopped when the test ends
    for d, (cx, cy, r) in enumerate([(2.7, 3.2, 1.0), (2.0, 4.5, 0.5)]):
        x, y = cx + r * math.cos(0.03 * k + d), cy + r * math.sin(0.03 * k + d)
        for ap in ("AP1", "AP2"):
            est = [(0, [x + 0.05, y], np.diag([0.04, 0.01])), (1, [x - 0.05, y], np.diag([0.02, 0.03]))]
            c.publish(f"csipos/v1/lab/reports/{ap}/dev{d}", encode_report("lab", ap, f"dev{d}", 1e9 + 0.04 * k, k, 1, est, calibrated=True), qos=1)
    time.sleep(0.04)
c.loop_stop()
PY
pids+=($!)
sleep 3

# The routes, and the event stream carrying positions.
$py - "$url" <<'PY'
import json, sys, urllib.request
url = sys.argv[1]
page = urllib.request.urlopen(url, timeout=10).read().decode()
assert "<canvas" in page and "EventSource" in page, "not the map page"
assert 'src="http' not in page and "<link" not in page, "the page fetches something from elsewhere"
site = json.loads(urllib.request.urlopen(url + "site", timeout=10).read())
assert site["site"] == "lab" and [a["name"] for a in site["aps"]] == ["AP1", "AP2"] and len(site["area_min_m"]) == 2, site
with urllib.request.urlopen(url + "events", timeout=10) as events:
    assert events.headers["Content-Type"].startswith("text/event-stream")
    got = []  # first each device's trail (device by device), then the new positions
    for _ in range(2000):
        line = events.readline().decode()
        if line.startswith("data: "):
            got.append(json.loads(line[6:]))
        if len({p["device"] for p in got}) == 2 and len(got) >= 20:
            break
assert {p["device"] for p in got} == {"dev0", "dev1"} and all(p["aps"] == ["AP1", "AP2"] for p in got), got[:2]
# Gaussian conflation of the four estimates per axis, times the calibration's 2.
for p in got:
    assert p["covariance_kind"] == "calibrated" and p["inputs_calibrated"] and p["ellipse_scales"] == [0.5, 1.5, 2.5], p
    assert abs(p["covariance"][0] - 2 / (2 / 0.04 + 2 / 0.02)) < 1e-12 and abs(p["covariance"][3] - 2 / (2 / 0.01 + 2 / 0.03)) < 1e-12, p
print(f"/, /site and /events serve the page, the floor ({len(site['aps'])} APs) and the positions, their covariances calibrated")
PY

# At most 16 event streams at once: a 17th is refused with 503 while they are open, and served
# again once one closes.
$py - "$url" <<'PY'
import sys, urllib.error, urllib.request
url = sys.argv[1] + "events?since=now"
streams = [urllib.request.urlopen(url, timeout=10) for _ in range(16)]
try:
    urllib.request.urlopen(url, timeout=10)
    raise SystemExit("a 17th event stream was served")
except urllib.error.HTTPError as e:
    assert e.code == 503, e.code
streams.pop().close()
for attempt in range(50):  # the server notices the closed stream at its next write
    try:
        urllib.request.urlopen(url, timeout=10).close()
        break
    except urllib.error.HTTPError as e:
        assert e.code == 503, e.code
        __import__("time").sleep(0.1)
else:
    raise SystemExit("a stream closed, yet a new one is still refused")
for s in streams:
    s.close()
print("16 event streams served at once, a 17th refused with 503 until one closed")
PY

# Hostile clients (bounded_http_server.h): slow headers from another address, 200 overlapping
# ranges, a POST that never sends its body.
$py - "$url" <<'PY'
import socket, sys, threading, time, urllib.parse, urllib.request
url = sys.argv[1]
host, port = urllib.parse.urlparse(url).hostname, urllib.parse.urlparse(url).port

def raw(request, source="127.0.0.1", timeout=5):
    """Sends bytes, returns (seconds to the answer's end, the answer)."""
    s = socket.create_connection((host, port), timeout=timeout, source_address=(source, 0))
    t0 = time.monotonic()
    s.sendall(request)
    answer = b""
    try:
        while chunk := s.recv(65536):
            answer += chunk
    except socket.timeout:
        pass
    s.close()
    return time.monotonic() - t0, answer

# Slow clients: 64 connections from another loopback address, each sending a header line every
# 0.5 s and never ending its headers. At most 8 are kept reading (the others closed at once), and
# those are cut 10 s after their first byte; meanwhile /site answers at once from 127.0.0.1.
closed_at = [None] * 64
def slow(i):
    try:
        s = socket.create_connection((host, port), timeout=30, source_address=("127.0.0.2", 0))
    except OSError:
        closed_at[i] = 0.0
        return
    t0 = time.monotonic()
    try:
        s.sendall(b"GET /site HTTP/1.1\r\n")
        for k in range(60):
            s.settimeout(0.5)
            try:
                if s.recv(4096) == b"":
                    break
            except socket.timeout:
                pass
            s.sendall(b"X-Slow-%d: 1\r\n" % k)
    except OSError:
        pass
    closed_at[i] = time.monotonic() - t0
    s.close()
threads = [threading.Thread(target=slow, args=(i,)) for i in range(64)]
for t in threads:
    t.start()
time.sleep(1.5)
answers = []
for _ in range(5):
    t0 = time.monotonic()
    body = urllib.request.urlopen(url + "site", timeout=10).read()
    answers.append(time.monotonic() - t0)
    assert body.startswith(b'{"aps"'), body[:40]
for t in threads:
    t.join()
early = sum(1 for c in closed_at if c < 2)
kept = sorted(c for c in closed_at if c >= 2)
assert max(answers) < 1.0, answers
assert early >= 56 and len(kept) <= 8 and all(9 <= c <= 13 for c in kept), closed_at
print(f"64 slow clients: {early} closed at once, {len(kept)} cut after {min(kept):.1f}-{max(kept):.1f} s; "
      f"/site answered meanwhile in at most {1000 * max(answers):.0f} ms")

# Range is ignored: 200 overlapping ranges get the page once, with 200.
t, plain = raw(b"GET / HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
t, ranged = raw(b"GET / HTTP/1.1\r\nHost: x\r\nConnection: close\r\nRange: bytes=" + b",".join([b"0-15000"] * 200) + b"\r\n\r\n")
assert ranged.startswith(b"HTTP/1.1 200") and b"multipart" not in ranged and len(ranged) < 2 * len(plain), (ranged[:80], len(ranged), len(plain))
# /events takes since=now or nothing: another value is a bad request, not one for everything.
t, bogus = raw(b"GET /events?since=bogus HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
assert bogus.startswith(b"HTTP/1.1 400"), bogus[:80]
t, twice = raw(b"GET /events?since=now&since=foo HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
assert twice.startswith(b"HTTP/1.1 400"), twice[:80]  # since given twice is not since=now
# ... and no answer offers ranges (cpp-httplib's HEAD would say "bytes").
t, head = raw(b"HEAD / HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
assert head.startswith(b"HTTP/1.1 200") and head.count(b"Accept-Ranges") == 1 and b"Accept-Ranges: none" in head, head[:200]
assert b"Accept-Ranges: none" in plain, plain[:200]
# Other methods get 405 at once, with a body or without one, and their connection closes.
for request, status in ((b"POST / HTTP/1.1\r\nHost: x\r\n\r\n", b"405"),
                        (b"POST /events HTTP/1.1\r\nHost: x\r\nContent-Length: 100\r\n\r\n", b"40"),
                        (b"DELETE /site HTTP/1.1\r\nHost: x\r\n\r\n", b"405")):
    t, answer = raw(request)
    assert answer.startswith(b"HTTP/1.1 " + status) and t < 2, (request, t, answer[:60])
# A GET announcing a body: answered, then closed; its bytes are no second request.
t, answer = raw(b"GET /site HTTP/1.1\r\nHost: x\r\nContent-Length: 40\r\n\r\nGET /nonexistent HTTP/1.1\r\nHost: x\r\n\r\n")
assert answer.startswith(b"HTTP/1.1 200") and answer.count(b"HTTP/1.1 ") == 1, answer[:200]
print(f"Range ignored ({len(ranged)} bytes for 200 ranges, {len(plain)} without); POST, DELETE answered at once; "
      "a GET's body is no request")
PY
# A second service on the page's port is refused, not given half the visitors (SO_REUSEPORT).
http_port=${url#http://127.0.0.1:}
http_port=${http_port%/}
set +e
"$csipos" fusion-service --site other --port "$port" --client-id second --http "127.0.0.1:$http_port" --idle-exit 2 2> "$work/second.txt"
rc=$?
set -e
[[ $rc -eq 1 ]] && grep -q "map page 127.0.0.1:$http_port: Address already in use" "$work/second.txt" ||
  fail "a second service on the map page's port: rc $rc, $(cat "$work/second.txt")"

# Headless Chromium: the rendered page's own count, and a screenshot.
# The page is drawn as it loads (the server writes the recent positions in); a profile of its own
# per start, or a second Chromium on one profile hands its work to the first.
browser=(timeout 60 chromium --headless --no-sandbox --disable-gpu --hide-scrollbars)
"${browser[@]}" --user-data-dir="$work/chromium-dom" --dump-dom "$url" > "$work/dom.html" 2> "$work/chromium.log" || fail "chromium: $(tail -3 "$work/chromium.log")"
grep -q 'data-devices="2"' "$work/dom.html" || fail "the page does not show two devices: $(grep -o '<body[^>]*>' "$work/dom.html")"
# Both devices drawn with the calibrated 95 % ellipse, and saying so.
[[ $(grep -ao 'data-ellipse="calibrated" data-ellipse95-scale="2.5"' "$work/dom.html" | wc -l) -eq 2 ]] &&
  [[ $(grep -ao 'calibrated 95 % ellipse</span>' "$work/dom.html" | wc -l) -eq 2 ]] ||
  fail "the page does not draw two calibrated ellipses: $(grep -ao 'id="devices".\{0,600\}' "$work/dom.html")"
grep -q "covariances of fixes of AP 'AP1', TX 0; AP 'AP1', TX 1; AP 'AP2', TX 0; AP 'AP2', TX 1 calibrated by" "$work/service.txt" ||
  fail "the service does not say it calibrates: $(cat "$work/service.txt")"
"${browser[@]}" --user-data-dir="$work/chromium-shot" --window-size=900,760 --screenshot="$work/map.png" "$url" 2>> "$work/chromium.log" >/dev/null ||
  fail "chromium: $(tail -3 "$work/chromium.log")"
cp "$work/map.png" live_map.png 2>/dev/null || true
$py - "$work/map.png" <<'PY'
import struct, sys, zlib
# A PNG decoder for what Chromium writes (8-bit RGB or RGBA, not interlaced): the five filters.
data = open(sys.argv[1], "rb").read()
assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
at, idat = 8, b""
while at < len(data):
    n, kind = struct.unpack(">I4s", data[at:at + 8])
    body = data[at + 8:at + 8 + n]
    if kind == b"IHDR":
        w, h, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", body)
    elif kind == b"IDAT":
        idat += body
    at += 12 + n
assert depth == 8 and colour in (2, 6) and interlace == 0, (depth, colour, interlace)
bpp = 3 if colour == 2 else 4
raw, stride = zlib.decompress(idat), w * bpp
rows, prev = [], bytearray(stride)
for y in range(h):
    f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
    for i in range(stride):
        a = line[i - bpp] if i >= bpp else 0
        b, c = prev[i], prev[i - bpp] if i >= bpp else 0
        if f == 1: line[i] = (line[i] + a) & 255
        elif f == 2: line[i] = (line[i] + b) & 255
        elif f == 3: line[i] = (line[i] + (a + b) // 2) & 255
        elif f == 4:
            p = a + b - c
            pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
            line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
    rows.append(line)
    prev = line
def count(rgb, tol=12):
    return sum(1 for line in rows[40:] for i in range(0, stride, bpp)
               if all(abs(line[i + k] - rgb[k]) <= tol for k in range(3)))
red, blue, ap = count((0xd3, 0x2f, 0x2f)), count((0x19, 0x76, 0xd2)), count((0x26, 0x32, 0x38))
# Each device's dot alone is ~100 pixels (radius 6); the AP triangles and labels more.
assert red > 80 and blue > 80 and ap > 100, (red, blue, ap)
print(f"screenshot {w} x {h}: device colours {red} and {blue} pixels, APs {ap} pixels")
PY
# SIGTERM with a page's event stream open: the service stops serving and exits 0, promptly.
$py -c "import sys, urllib.request; r = urllib.request.urlopen(sys.argv[1] + 'events', timeout=30); [r.readline() for _ in range(100000)]" \
  "$url" > /dev/null 2>&1 &
pids+=($!)
sleep 1
kill -TERM "$service"
for ((i = 0; i < 100; i++)); do kill -0 "$service" 2>/dev/null || break; sleep 0.1; done
kill -0 "$service" 2>/dev/null && fail "the service did not stop within 10 s of SIGTERM with a page open"
wait "$service" || fail "the service exited $? on SIGTERM: $(tail -3 "$work/service.txt")"
echo "PASS"
