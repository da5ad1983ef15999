#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Real captures through the CLI: import every fixture format (with ground truth, a fixed
# position and a survey), match two campaigns into a two-AP dataset, and run the imported data
# through train / predict / evaluate and the experiment runner unchanged. Bad input: one line
# naming the problem, non-zero exit, no output file.
set -euo pipefail
csipos=$1
fixtures=$2
if [[ ! -d $fixtures ]]; then
  echo "SKIPPED: the reference captures are not at '$fixtures' (set -DCSIPOS_FIXTURES_DIR=DIR)"
  exit 77
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
nex=$fixtures/nexmon
intel=$fixtures/intel5300/example.dat

# Ground truth for the 43455c0 capture: a straight 1 m/s track along x, 100 Hz, in mm and ms,
# starting 0.5 s into the capture (so the first rows fall outside the coverage).
/usr/bin/python3 - "$nex/example_43455c0.pcap" "$work" <<'PY'
import struct, sys
raw = open(sys.argv[1], "rb").read()
ts, off = [], 24
while off < len(raw):
    s, us, incl, _ = struct.unpack("<IIII", raw[off:off + 16]); ts.append(s + 1e-6 * us); off += 16 + incl
t0, t1 = ts[0] + 0.5, ts[-1]
with open(f"{sys.argv[2]}/gt.csv", "w") as f:
    f.write("t_ms,x_mm,y_mm\n")
    n = int((t1 - t0) * 100) + 1
    for i in range(n + 1):
        t = t0 + i / 100
        f.write(f"{1000 * t:.3f},{1000 * (t - ts[0]):.3f},{500 + 200 * ((i // 50) % 2):.3f}\n")
with open(f"{sys.argv[2]}/gt_b.csv", "w") as f:  # the second campaign: the same track, 1 cm off
    f.write("t_ms,x_mm,y_mm\n")
    for i in range(n + 1):
        t = t0 + i / 100
        f.write(f"{1000 * t:.3f},{1000 * (t - ts[0]) + 10:.3f},{500 + 200 * ((i // 50) % 2):.3f}\n")
PY
"$csipos" import nexmon --chip 43455c0 --capture "$nex/example_43455c0.pcap" --gt "$work/gt.csv" \
  --gt-columns t_ms,x_mm,y_mm --gt-time-unit-s 0.001 --gt-unit-m 0.001 --out "$work/a.h5" > "$work/a.txt"
grep -q "dropped [0-9]* outside its coverage" "$work/a.txt" || fail "alignment summary: $(cat "$work/a.txt")"
grep -q "wrote '$work/a.h5': [0-9]* rows, 1 x 1 antennas, W = 256 (241 trained tones), 80 MHz at 5.210 GHz" "$work/a.txt" \
  || fail "import summary: $(cat "$work/a.txt")"
"$csipos" import nexmon --chip 43455c0 --capture "$nex/example_43455c0.pcap" --gt "$work/gt_b.csv" --ap-name AP2 \
  --gt-columns t_ms,x_mm,y_mm --gt-time-unit-s 0.001 --gt-unit-m 0.001 --out "$work/b.h5" >/dev/null
"$csipos" inspect "$work/a.h5" | grep -q "1 RX x 1 TX" || fail "inspect imported"

# The other formats.
"$csipos" import nexmon --chip 4366c0 --capture "$nex/example_4366c0.pcap" --position 1 2 --ap-name AP3 --out "$work/c.h5" \
  | grep -q "kept 293 rows" || fail "4366c0 import"
"$csipos" import nexmon --chip 4358 --capture "$nex/example_4358.pcap" --position 1 2 --out "$work/d.h5" \
  | grep -q "1 row, 2 x 2 antennas" || fail "4358 import: 4 packets = 2 cores x 2 streams = one row"
mkdir "$work/survey"
cp "$intel" "$work/survey/p1.dat"; cp "$intel" "$work/survey/p2.dat"; cp "$intel" "$work/survey/extra.dat"
printf 'file,x,y\np1.dat,0.5,0.5\np2.dat,1.5,0.5\n' > "$work/coords.csv"
"$csipos" import intel5300 --survey "$work/survey" --coords "$work/coords.csv" --max-per-file 20 --out "$work/s.h5" > "$work/s.txt"
grep -q "2 files listed in '$work/coords.csv'; skipped 1 unlisted: extra.dat" "$work/s.txt" || fail "survey: $(cat "$work/s.txt")"
grep -q "40 rows, 3 x 2 antennas, W = 64 (30 trained tones)" "$work/s.txt" || fail "survey rows: $(cat "$work/s.txt")"

# Matching: the second track is 1 cm off the first and ~1 cm between rows, so nearly every row
# pairs, no pair is beyond the limit, and each row is used once.
"$csipos" match --in "$work/a.h5" --in "$work/b.h5" --out "$work/ab.h5" > "$work/m.txt"
rows=$(sed -n "s/^wrote '.*': \([0-9]*\) rows; pair distance mean [0-9.]* cm, max \([0-9.]*\) cm (limit 3.00 cm)$/\1 \2/p" "$work/m.txt")
read -r n max <<< "$rows"
[[ -n "$n" && $n -gt 500 ]] && awk "BEGIN { exit !($max <= 3.0) }" || fail "match: $(cat "$work/m.txt")"
"$csipos" inspect "$work/ab.h5" | grep -q "access points   2" || fail "matched dataset has two APs"

# Imported data through training, prediction, evaluation and the experiment runner.
small=(--hidden 32 32 16 16 16 --epochs 2 --batch 32 --grid 4 --threads 2)
"$csipos" train --train "$work/a.h5" --out "$work/m.ckpt" --quiet "${small[@]}" >/dev/null 2>&1 || fail "train on imported"
"$csipos" predict --model "$work/m.ckpt" --in "$work/a.h5" --out "$work/p.h5" >/dev/null
"$csipos" evaluate --pred "$work/p.h5" --truth "$work/a.h5" | grep -q "mean" || fail "evaluate imported"
"$csipos" experiment --train "$work/ab.h5" --test "$work/ab.h5" --out "$work/exp" "${small[@]}" --no-extra > "$work/e.txt" 2>&1 \
  || fail "experiment on matched data: $(tail -3 "$work/e.txt")"
grep -q '"name": "2 NN, Gaussian conflation"' "$work/exp/results.json" || fail "experiment picked multi-point"

# An AX210 owner's path: FeitCSI captures at reference points (here the fixture's HE-SU 20 MHz
# file at three points, and a VHT80 file that the survey leaves out for its shape), imported
# as a survey, trained on and predicted.
feit=$fixtures/feitcsi
mkdir "$work/ax"
for p in p1 p2 p3; do cp "$feit/HESU20_5500.csi" "$work/ax/$p.csi"; done
cp "$feit/VHT80_5500.csi" "$work/ax/p4.csi"
printf 'file,x,y\np1.csi,0.5,0.5\np2.csi,1.5,0.5\np3.csi,1.0,1.5\np4.csi,2,2\n' > "$work/ax/coords.csv"
"$csipos" import feitcsi --survey "$work/ax" --coords "$work/ax/coords.csv" --carrier-mhz 5500 --out "$work/ax.h5" > "$work/ax.txt"
grep -q "left out 1 file of another shape than the 3 kept .*: p4.csi: 2 x 1 antennas, W = 256 (234 trained tones)" "$work/ax.txt" &&
  grep -q "wrote '$work/ax.h5': 84 rows, 2 x 1 antennas, W = 256 (234 trained tones), 20 MHz at 5.500 GHz" "$work/ax.txt" ||
  fail "feitcsi survey: $(cat "$work/ax.txt")"
"$csipos" inspect "$work/ax.h5" | grep -q "spacing 78.1 kHz" || fail "HE grid: $("$csipos" inspect "$work/ax.h5")"
"$csipos" train --train "$work/ax.h5" --out "$work/ax.ckpt" --quiet --hidden 32 32 16 16 16 --epochs 2 --batch 32 --threads 2 --grid-file "$work/ax/coords.csv" >/dev/null 2>&1 ||
  fail "train on FeitCSI data"
"$csipos" predict --model "$work/ax.ckpt" --in "$work/ax.h5" --out "$work/ax-p.h5" >/dev/null || fail "predict on FeitCSI data"
"$csipos" evaluate --pred "$work/ax-p.h5" --truth "$work/ax.h5" | grep -q "mean" || fail "evaluate FeitCSI data"
# Every FeitCSI fixture imports; the real ESP32 log and the mixed 5300 log too, with the
# other shapes counted.
for f in "$feit"/*.csi; do
  "$csipos" import feitcsi --capture "$f" --position 1 2 --out "$work/feit.h5" | grep -q "dropped none" || fail "import $f"
done
"$csipos" import esp32 --capture "$fixtures/esp32/example_data.csv" --position 1 2 --out "$work/esp.h5" | grep -q "kept 60 rows" ||
  fail "real ESP32 log"
"$csipos" import intel5300 --capture "$fixtures/intel5300/log.all_csi.6.7.6.dat" --position 1 2 --select-antennas 3x2 \
  --out "$work/mixed.h5" | grep -q "kept 9 rows; dropped: 10 another shape: 3 x 1 antennas" || fail "mixed 5300 log"

# Bad input.
check_error() {  # expected-substring, command...
  local want=$1; shift
  set +e; "$@" > "$work/out.txt" 2> "$work/err.txt"; local rc=$?; set -e
  [[ $rc -ne 0 ]] || fail "exit 0 for: $*"
  grep -q "$want" "$work/err.txt" || fail "expected '$want' from: $* -- got: $(cat "$work/err.txt")"
  [[ $(wc -l < "$work/err.txt") -eq 1 ]] || fail "more than one error line: $(cat "$work/err.txt")"
}
check_error "cannot read '$work/nope.pcap'" "$csipos" import nexmon --capture "$work/nope.pcap" --position 0 0 --out "$work/x.h5"
check_error "unknown Nexmon chip '4360'" "$csipos" import nexmon --chip 4360 --capture "$nex/example_4358.pcap" --position 0 0 --out "$work/x.h5"
check_error "'$work/coords2.csv' line 2: 'p9.dat' does not exist" bash -c "printf 'file,x,y\np9.dat,0,0\n' > '$work/coords2.csv'; '$csipos' import intel5300 --survey '$work/survey' --coords '$work/coords2.csv' --out '$work/x.h5'"
head -c 100000 "$nex/example_4366c0.pcap" > "$work/cut.pcap"
"$csipos" import nexmon --capture "$work/cut.pcap" --position 0 0 --out "$work/cut.h5" | grep -q "1 truncated record at the end of the capture" \
  || fail "cut capture not counted"
check_error "no rows to write" "$csipos" import nexmon --chip 4366c0 --capture "$nex/example_4366c0.pcap" --mac 00:00:00:00:00:01 --position 0 0 --out "$work/x.h5"
check_error "'$work/c.h5' does not fit '$work/a.h5': 5.530 vs 5.210 GHz" "$csipos" match --in "$work/a.h5" --in "$work/c.h5" --out "$work/x.h5"
"$csipos" import nexmon --chip 43455c0 --capture "$nex/example_43455c0.pcap" --position 50 50 --ap-name AP5 --out "$work/far.h5" >/dev/null
check_error "no samples of" "$csipos" match --in "$work/a.h5" --in "$work/far.h5" --out "$work/x.h5"
check_error "both have an AP named 'AP1'" "$csipos" match --in "$work/a.h5" --in "$work/a.h5" --out "$work/x.h5"
[[ ! -e "$work/x.h5" ]] || fail "a failed command left an output file"
echo "cli_import_match: ok"
