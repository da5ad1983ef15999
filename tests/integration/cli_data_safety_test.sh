#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# A user's data is safe (the cases not covered by the other scripts): outputs never
# replace inputs, data from different sources or rooms is not combined silently, an interrupted
# experiment leaves its report directory as the last complete run left it, and every refusal is
# one line naming the thing, with exit 2 for usage errors and 1 for the rest. After each refusal
# every input and earlier output is byte-identical.
set -euo pipefail
csipos=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
# refused RC FRAGMENT command...: exit RC, FRAGMENT in stderr, one error line ("csipos <command>: ...").
refused() {
  local want_rc=$1 want=$2; shift 2
  set +e; "$@" > /dev/null 2> "$work/err.txt"; local rc=$?; set -e
  [[ $rc -eq $want_rc ]] || fail "'$*' exited $rc, not $want_rc: $(cat "$work/err.txt")"
  grep -qF -- "$want" "$work/err.txt" || fail "'$*': expected '$want', got: $(cat "$work/err.txt")"
  [[ $(grep -c "^csipos [a-z-]*: " "$work/err.txt") -eq 1 ]] || fail "'$*': not one error line: $(cat "$work/err.txt")"
  [[ $(grep -vc "^csipos [a-z-]*: \|^Run 'csipos\|^simulating " "$work/err.txt") -eq 0 ]] || fail "'$*': other output: $(cat "$work/err.txt")"
}
sums() { find "$work" -type f -not -name err.txt -print0 | sort -z | xargs -0 md5sum; }
small=(--hidden 32 32 32 32 32 --epochs 2 --batch 32 --threads 2)

"$csipos" simulate --scenario lab-los --out "$work/lab" --train 300 --test 60 >/dev/null 2>&1
"$csipos" simulate --scenario kitchen-nlos --out "$work/kitchen" --train 40 --test 30 >/dev/null 2>&1
"$csipos" simulate --scenario lab-los --out "$work/one" --train 1 --test 1 >/dev/null 2>&1
"$csipos" simulate --scenario livingroom-multipoint --out "$work/mp" --train 300 --test 60 >/dev/null 2>&1
"$csipos" train --train "$work/lab/train.h5" --out "$work/g6.ckpt" --grid 6 "${small[@]}" >/dev/null 2>&1
"$csipos" train --train "$work/lab/train.h5" --out "$work/g4.ckpt" --grid 4 "${small[@]}" >/dev/null 2>&1
"$csipos" predict --model "$work/g6.ckpt" --in "$work/lab/test.h5" --out "$work/p6.h5" >/dev/null
"$csipos" train --train "$work/lab/train.h5" --out "$work/g6s2.ckpt" --grid 6 --seed 2 "${small[@]}" >/dev/null 2>&1
"$csipos" predict --model "$work/g6s2.ckpt" --in "$work/lab/test.h5" --out "$work/p6s2.h5" >/dev/null
"$csipos" predict --model "$work/g4.ckpt" --in "$work/lab/test.h5" --out "$work/p4.h5" >/dev/null
# Coordinate models of two APs.
"$csipos" train --train "$work/mp/train.h5" --ap 0 --output coords --out "$work/c0.ckpt" "${small[@]}" >/dev/null 2>&1
"$csipos" train --train "$work/mp/train.h5" --ap 1 --output coords --out "$work/c1.ckpt" "${small[@]}" >/dev/null 2>&1
"$csipos" predict --model "$work/c0.ckpt" --in "$work/mp/test.h5" --out "$work/pc0.h5" >/dev/null
"$csipos" predict --model "$work/c1.ckpt" --in "$work/mp/test.h5" --out "$work/pc1.h5" >/dev/null
# A dataset of as many trained tones as the models', one of them another.
/usr/bin/python3 - "$work/lab/test.h5" "$work/shifted.h5" <<'PY'
import shutil, sys, h5py
shutil.copy(sys.argv[1], sys.argv[2])
with h5py.File(sys.argv[2], "r+") as f:
    used = f["subcarriers_used"][:]
    used[-1] += 1
    del f["subcarriers_used"]
    f["subcarriers_used"] = used
PY
# A dataset whose target area is not where its positions are (the header of another room).
/usr/bin/python3 - "$work/lab/train.h5" "$work/far.h5" <<'PY'
import shutil, sys, h5py
shutil.copy(sys.argv[1], sys.argv[2])
with h5py.File(sys.argv[2], "r+") as f:
    f.attrs["area_min_m"], f.attrs["area_max_m"] = [100.0, 100.0], [101.0, 101.0]
PY
before=$(sums)

# Outputs that name an input.
refused 1 "is also an input" "$csipos" match --in "$work/mp/train.h5" --in "$work/lab/train.h5" --out "$work/lab/train.h5"
# Two seeds of one network: the conflations would count its evidence twice; --members averages them.
for m in "gauss|Gaussian conflation" "prob|prob. conflation" "gauss-full|Gaussian conflation (full cov.)"; do
  refused 2 "--pred '$work/p6.h5' and '$work/p6s2.h5' are both AP 'AP1', TX all: ${m#*|} would count one receiver's evidence twice" \
    "$csipos" fuse --method "${m%%|*}" --pred "$work/p6.h5" --pred "$work/p6s2.h5" --out "$work/f.h5"
done
"$csipos" fuse --method avg --pred "$work/p6.h5" --pred "$work/p6s2.h5" --out "$work/seeds-avg.h5" >/dev/null
"$csipos" fuse --method gauss --members 2 --pred "$work/p6.h5" --pred "$work/p6s2.h5" --out "$work/seeds-gauss.h5" >/dev/null
rm "$work/seeds-avg.h5" "$work/seeds-gauss.h5"
# Outputs that name a file of another kind: someone's data, not the command's last output.
refused 1 "'$work/lab/train.h5' exists and is a csipos dataset, not a csipos prediction file: name another output file, or remove it first" \
  "$csipos" predict --model "$work/g6.ckpt" --in "$work/lab/test.h5" --out "$work/lab/train.h5"
refused 1 "'$work/p6.h5' exists and is a csipos prediction file, not a csipos model checkpoint" \
  "$csipos" train --train "$work/lab/train.h5" --out "$work/p6.h5" "${small[@]}"
refused 1 "'$work/lab/train.h5' exists and is an HDF5 file, not an evaluate summary (JSON)" \
  "$csipos" evaluate --pred "$work/p6.h5" --truth "$work/lab/test.h5" --json "$work/lab/train.h5"
"$csipos" simulate --scenario lab-los --dump-config > "$work/my-room.json"
refused 1 "'$work/my-room.json' exists and is another JSON file, not an evaluate summary (JSON)" \
  "$csipos" evaluate --pred "$work/p6.h5" --truth "$work/lab/test.h5" --json "$work/my-room.json"
"$csipos" evaluate --pred "$work/p6.h5" --truth "$work/lab/test.h5" --json "$work/summary.json" >/dev/null
"$csipos" evaluate --pred "$work/p6.h5" --truth "$work/lab/test.h5" --json "$work/summary.json" >/dev/null  # its own kind: replaced
rm "$work/my-room.json" "$work/summary.json"
refused 1 "'$work/g6.ckpt' exists and is a csipos model checkpoint, not a csipos dataset" \
  "$csipos" import nexmon --capture "$work/lab/test.h5" --position 1 1 --out "$work/g6.ckpt"
# Another room with the same antennas and OFDM grid: its positions are in another frame.
refused 1 "model was trained on scenario 'lab-los', '$work/kitchen/test.h5' is scenario 'kitchen-nlos'" \
  "$csipos" predict --model "$work/g6.ckpt" --in "$work/kitchen/test.h5" --out "$work/pk.h5"
[[ ! -e "$work/pk.h5" ]] || fail "a refused predict wrote output"
# Truth of another length (another dataset).
refused 1 "was predicted on" "$csipos" evaluate --pred "$work/p6.h5" --truth "$work/kitchen/test.h5"
# Conflation needs one grid; the order of the inputs does not matter.
refused 1 "have maps on different grids (36 and 16 points)" "$csipos" fuse --method prob --pred "$work/p6.h5" --pred "$work/p4.h5" --out "$work/f.h5"
refused 1 "have maps on different grids (16 and 36 points)" "$csipos" fuse --method gauss --pred "$work/p4.h5" --pred "$work/p6.h5" --out "$work/f.h5"
# Usage errors: exit 2, the flag and its range in user terms (no 309-digit bound, no struct names).
refused 2 "--lr: value -1; must be in (0, 1]" "$csipos" train --train "$work/lab/train.h5" --out "$work/x.ckpt" --lr -1
grep -q "training_config\|[0-9]\{40\}" "$work/err.txt" && fail "internals in: $(cat "$work/err.txt")"
refused 2 "--epochs" "$csipos" train --train "$work/lab/train.h5" --out "$work/x.ckpt" --epochs abc
refused 2 "--threads -1: must be in [1," "$csipos" features --in "$work/lab/test.h5" --out "$work/x.h5" --threads -1
refused 2 "--tx: value x; must be a whole number >= 0, or all" "$csipos" train --train "$work/lab/train.h5" --out "$work/x.ckpt" --tx x
refused 1 "AP 'x' does not exist: '$work/lab/train.h5' has APs 'AP1' (or their indices 0..0)" "$csipos" train --train "$work/lab/train.h5" --out "$work/x.ckpt" --ap x
refused 1 "AP '4294967296' does not exist" "$csipos" features --in "$work/lab/test.h5" --out "$work/x.h5" --ap 4294967296  # not AP 0 wrapped round
refused 2 "--tx: value 4294967296; must be a whole number >= 0, or all" "$csipos" train --train "$work/lab/train.h5" --out "$work/x.ckpt" --tx 4294967296
refused 2 "--hidden" "$csipos" train --train "$work/lab/train.h5" --out "$work/x.ckpt" --hidden 1 2
# Runtime errors: the file and the system's reason.
refused 1 "cannot read '$work/lab': is a directory, not a file" "$csipos" features --in "$work/lab" --out "$work/x.h5"
refused 1 "cannot read '$work/lab': is a directory, not a file" "$csipos" inspect "$work/lab"
if [[ -d /proc/self ]]; then  # a directory where nothing can be created, even by root
  refused 1 "cannot write '/proc/x.h5': No such file or directory" "$csipos" features --in "$work/lab/test.h5" --out /proc/x.h5
fi
# One network's predictions twice; outputs that are links or devices; filters no frame passes.
cp "$work/p6.h5" "$work/p6-copy.h5"
refused 2 "hold the same predictions: one network's evidence would count twice" \
  "$csipos" fuse --method prob --pred "$work/p6.h5" --pred "$work/p6-copy.h5" --out "$work/f.h5"
rm "$work/p6-copy.h5"
# An optional output named by an empty word (an unset shell variable) is a usage error, not "none".
refused 2 "--json: an output file name is empty" "$csipos" evaluate --pred "$work/p6.h5" --truth "$work/lab/test.h5" --json ""
refused 2 "--save-weights: an output file name is empty" \
  "$csipos" fuse --method nn --pred "$work/p6.h5" --pred "$work/p4.h5" --out "$work/f.h5" --save-weights ""
ln -s "$work/p6.h5" "$work/link.h5"
refused 1 "'$work/link.h5' is a symbolic link (to '$work/p6.h5'); name the file to write itself" \
  "$csipos" predict --model "$work/g6.ckpt" --in "$work/lab/test.h5" --out "$work/link.h5"
rm "$work/link.h5"
refused 1 "'/dev/null' is not a regular file" "$csipos" predict --model "$work/g6.ckpt" --in "$work/lab/test.h5" --out /dev/null
"$csipos" export-nexmon --in "$work/lab/test.h5" --out-dir "$work/frames" >/dev/null
[[ ! -e "$work/.frames.lock" && ! -e "$work/.frames.partial" ]] || fail "export-nexmon left files beside its directory: $(ls -a "$work")"
refused 2 "--channel: value 200; must be in [1, 196]" \
  "$csipos" import nexmon --chip 4366c0 --capture "$work/frames/AP1.pcap" --position 1 1 --channel 200 --out "$work/imp.h5"
refused 2 "--intel-channel: value 300; must be in [1, 196]" \
  "$csipos" import intel5300 --capture "$work/frames/AP1.pcap" --position 1 1 --intel-channel 300 --out "$work/imp.h5"
refused 2 "--position 1 nan; every coordinate must be a finite number" \
  "$csipos" import nexmon --capture "$work/frames/AP1.pcap" --position 1 nan --out "$work/imp.h5"
refused 2 "--capture '$work/frames/../frames/AP1.pcap' is given twice (as '$work/frames/AP1.pcap')" \
  "$csipos" import nexmon --capture "$work/frames/AP1.pcap" --capture "$work/frames/../frames/AP1.pcap" --position 1 1 --out "$work/imp.h5"
# One command's output directory is not another's to replace (each replaces its own as a whole).
refused 1 "'$work/frames' holds the output of 'csipos export-nexmon'; 'csipos experiment' would replace it" \
  "$csipos" experiment --train "$work/lab/train.h5" --test "$work/lab/test.h5" --out "$work/frames" --suite compare
[[ -f "$work/frames/AP1.pcap" ]] || fail "a refused experiment touched export-nexmon's directory"
refused 1 "nexmon bandwidth filter = 0 MHz; must be 20, 40, 80 or 160" \
  "$csipos" import nexmon --chip 4366c0 --capture "$work/frames/AP1.pcap" --position 1 1 --bandwidth-mhz 0 --out "$work/imp.h5"
# A frame names its chip (4366c0's exports do too): decoded as another's it is skipped, counted.
refused 1 "kept 0 rows; dropped: 480 of chip 4366c0 by its header, not --chip's" \
  "$csipos" import nexmon --chip 4358 --capture "$work/frames/AP1.pcap" --position 1 1 --out "$work/imp.h5"
refused 2 "--q-before-i is the int16 order of 4339 and 43455c0 firmware; --chip 4366c0 stores no int16 pairs" \
  "$csipos" import nexmon --q-before-i --capture "$work/frames/AP1.pcap" --position 1 1 --out "$work/imp.h5"
rm -r "$work/frames"
# A 16-bit chip's export carries the CSI (each row scaled into its integers), not rounded zeros.
"$csipos" export-nexmon --in "$work/lab/test.h5" --chip 4339 --out-dir "$work/frames16" >/dev/null
"$csipos" import nexmon --chip 4339 --capture "$work/frames16/AP1.pcap" --position 1 1 --out "$work/imp16.h5" >/dev/null
/usr/bin/python3 - "$work/imp16.h5" "$work/lab/test.h5" <<'PY' || fail "a 4339 export lost its CSI"
import sys, h5py, numpy as np
with h5py.File(sys.argv[1]) as a, h5py.File(sys.argv[2]) as b:
    got, want = a["ap/0/csi"][()], b["ap/0/csi"][()]
got = got["r"] + 1j * got["i"] if got.dtype.names else got
want = want["r"] + 1j * want["i"] if want.dtype.names else want
g, w = got.reshape(len(got), -1), want.reshape(len(want), -1)
cos = np.abs(np.sum(g * np.conj(w), 1)) / (np.linalg.norm(g, axis=1) * np.linalg.norm(w, axis=1))
assert np.abs(got).max() > 1000 and cos.min() > 0.99, (np.abs(got).max(), cos.min())  # 16-bit rounding
PY
rm -r "$work/frames16" "$work/imp16.h5"
# experiment: train and test of two rooms, and simulation options given with files, refused at start.
set +e
"$csipos" experiment --train "$work/lab/train.h5" --test "$work/kitchen/test.h5" --out "$work/exp-rooms" --suite compare \
  > /dev/null 2> "$work/err.txt"
rc=$?
set -e
[[ $rc -eq 1 ]] && grep -qF "is scenario 'lab-los', '$work/kitchen/test.h5' is 'kitchen-nlos': another room" "$work/err.txt" &&
  ! grep -q "1 NN" "$work/err.txt" || fail "experiment on two rooms: rc $rc, $(cat "$work/err.txt")"
refused 2 "--sim-seed shapes the simulated campaign of --scenario; with --train and --test it would do nothing" \
  "$csipos" experiment --train "$work/lab/train.h5" --test "$work/lab/test.h5" --out "$work/exp-rooms" --sim-seed 5
[[ ! -e "$work/exp-rooms" && ! -e "$work/.exp-rooms.lock" ]] || fail "a refused experiment left files"
refused 2 "--max-dist-m: value 0; must be > 0" "$csipos" match --in "$work/lab/test.h5" --in "$work/kitchen/test.h5" --max-dist-m 0 --out "$work/x.h5"
refused 1 "--taps = 300; must be in [1, " "$csipos" features --in "$work/lab/test.h5" --taps 300 --out "$work/x.h5"
refused 2 "--temperature: value 0; must be in (0, 1e+06]" \
  "$csipos" fuse --method prob --pred "$work/p6.h5" --pred "$work/p4.h5" --out "$work/f.h5" --temperature 0
refused 2 "--lr: value inf; must be in (0, 1]" "$csipos" train --train "$work/lab/train.h5" --out "$work/x.ckpt" --lr inf
refused 1 "$work/lab/train.h5: --first-tap = 1000; must be in [-128, 128]" \
  "$csipos" train --train "$work/lab/train.h5" --out "$work/x.ckpt" --first-tap 1000
# No setting is "unbounded" by inf: an infinite value is refused by its flag (--track-q inf made
# every tracked position NaN, --interval inf every frame time).
refused 2 "--track-q: value inf; must be finite and >= 0" "$csipos" fusion-service --site lab --track-q inf
refused 2 "--variance-floor: value inf; must be finite and" "$csipos" fusion-service --site lab --variance-floor inf
refused 2 "--track-initial-speed: value inf; must be finite and" \
  "$csipos" experiment --train "$work/lab/train.h5" --test "$work/lab/test.h5" --out "$work/x-exp" --track-initial-speed inf
refused 2 "--rate: value inf; must be finite and >= 0" "$csipos" agent --site lab --ap AP1 --model "$work/g6.ckpt" --replay "$work/p6.h5" --rate inf
refused 2 "--interval: value inf; must be in (0, 3600]" "$csipos" export-nexmon --in "$work/lab/test.h5" --out-dir "$work/x-frames" --interval inf
refused 2 "--gt-unit-m: value inf; must be finite and > 0" \
  "$csipos" import esp32 --capture "$work/lab/test.h5" --gt "$work/lab/test.h5" --gt-unit-m inf --out "$work/x.h5"
refused 2 "--variance-floor raises the variances Gaussian conflation divides by: it is for --method gauss and gauss-full, not prob" \
  "$csipos" fusion-service --site lab --method prob --variance-floor 1
# The page's floor and the maps' grid from two rooms: refused before the broker is tried.
refused 1 "--floor '$work/kitchen/test.h5' (room 'kitchen-nlos', area" \
  "$csipos" fusion-service --site lab --method prob --grid-from "$work/lab/train.h5" --floor "$work/kitchen/test.h5" --http 127.0.0.1:0
refused 2 "--model '$work/g6.ckpt' is given twice" \
  "$csipos" agent --site lab --ap AP1 --model "$work/g6.ckpt" --model "$work/g6.ckpt" --replay "$work/p6.h5"
refused 2 "--udp-port is for Nexmon frames (--format nexmon); --format picoscenes records carry whole packets" \
  "$csipos" agent --site lab --ap AP1 --format picoscenes --model "$work/g6.ckpt" --replay "$work/p6.h5" --udp-port 5000
refused 2 "--ap is given 2 times; give it once" "$csipos" train --train "$work/lab/train.h5" --out "$work/x.ckpt" --ap 0 --ap 1
set +e
"$csipos" train --train "$work/far.h5" --out "$work/x.ckpt" --epochs 1 > /dev/null 2> "$work/err.txt"
rc=$?
set -e
[[ $rc -eq 1 && ! -e "$work/x.ckpt" ]] &&
  grep -qF "none of the 300 positions of '$work/far.h5' lies inside the grid's hull (the grid spans [100, 100] to [101, 101] m)" "$work/err.txt" ||
  fail "a grid of another area than the positions: rc $rc, $(cat "$work/err.txt")"
refused 2 "--augment-gain-db requires --augment" "$csipos" train --train "$work/lab/train.h5" --out "$work/x.ckpt" --augment-gain-db 2
refused 2 "--epochs trains NN fusion's layer: it is for --method nn, not gauss" \
  "$csipos" fuse --method gauss --pred "$work/p6.h5" --pred "$work/p4.h5" --out "$work/f.h5" --epochs 3
# Coordinate models: averaging fuses their positions (and has no spread to report); Gaussian
# conflation, which weighs by variances, is refused.
"$csipos" fuse --method avg --pred "$work/pc0.h5" --pred "$work/pc1.h5" --out "$work/fc.h5" >/dev/null
/usr/bin/python3 - "$work/pc0.h5" "$work/pc1.h5" "$work/fc.h5" <<'PY' || fail "averaging of coordinate models"
import sys, h5py, numpy as np
(a, b, f) = (h5py.File(p) for p in sys.argv[1:])
assert np.allclose(f["positions_est"][()], (a["positions_est"][()] + b["positions_est"][()]) / 2)
assert "variance" not in f or f["variance"].size == 0, "a spread from unknown variances"
PY
refused 1 "'$work/pc0.h5' has no variances (a coordinate model's); Gaussian conflation weighs by them" \
  "$csipos" fuse --method gauss --pred "$work/pc0.h5" --pred "$work/pc1.h5" --out "$work/f.h5"
rm "$work/fc.h5"
# A FIFO or a directory as an input is refused at once (opening a FIFO would wait for a writer).
mkfifo "$work/fifo"
refused 1 "not a regular file" timeout 20 "$csipos" inspect "$work/fifo"
refused 1 "cannot read '$work/fifo': not a regular file (a device, pipe or socket)" \
  timeout 20 "$csipos" import feitcsi --capture "$work/fifo" --position 1 1 --out "$work/x.h5"
mkdir -p "$work/capdir"
refused 1 "cannot read '$work/capdir': it is a directory, not a file" \
  "$csipos" import intel5300 --capture "$work/capdir" --position 1 1 --out "$work/x.h5"
rm "$work/fifo"
rmdir "$work/capdir"
set +e; "$csipos" train --train "$work/one/train.h5" --out "$work/x.ckpt" --batch 2 > /dev/null 2> "$work/err.txt"; rc=$?; set -e
[[ $rc -eq 1 ]] && grep -q "csipos train: only 1 training row; training needs at least 2" "$work/err.txt" && [[ ! -e "$work/x.ckpt" ]] ||
  fail "train on 1 row: $rc $(cat "$work/err.txt")"
# Alternatives given together; an option of another rule.
refused 2 "--grid excludes --grid-file" "$csipos" train --train "$work/lab/train.h5" --out "$work/x.ckpt" --grid 5 --grid-file "$work/g.csv"
refused 2 "--temperature tempers probability conflation: it is for --method prob" \
  "$csipos" fuse --method gauss --temperature 2 --pred "$work/p6.h5" --out "$work/f.h5"
# As many trained tones as the model's, one of them another: the message names it.
refused 1 "model was trained on other tones than '$work/shifted.h5' has (both 242 of W = 256): its trained tone 241 is subcarrier 122, the file's 123" \
  "$csipos" predict --model "$work/g6.ckpt" --in "$work/shifted.h5" --out "$work/x.h5"
refused 1 "rows need about 16.4 PB in '$work/huge'" "$csipos" simulate --scenario lab-los --out "$work/huge" --train 1000000000000
[[ ! -e "$work/huge" ]] || fail "a refused simulate created its directory"
[[ "$(sums)" == "$before" ]] || fail "a refused command changed a file"

# Averaging uses only each map's mean: maps on different grids fuse (in either order), to the
# mean of the estimates, and the output has no map.
"$csipos" fuse --method avg --pred "$work/p6.h5" --pred "$work/p4.h5" --out "$work/a64.h5" >/dev/null
"$csipos" fuse --method avg --pred "$work/p4.h5" --pred "$work/p6.h5" --out "$work/a46.h5" >/dev/null
/usr/bin/python3 - "$work" <<'PY'
import sys, h5py, numpy as np
w = sys.argv[1]
a, b = h5py.File(f"{w}/p6.h5"), h5py.File(f"{w}/p4.h5")
for name in ("a64", "a46"):
    with h5py.File(f"{w}/{name}.h5") as f:
        assert "probmaps" not in f, name
        assert np.allclose(f["positions_est"][:], (a["positions_est"][:] + b["positions_est"][:]) / 2, atol=1e-12), name
PY

# Empty datasets are errors, not "n = 0, mean 0.00 cm".
cp "$work/lab/test.h5" "$work/empty.h5"
/usr/bin/python3 -c "
import h5py, sys
with h5py.File(sys.argv[1], 'r+') as f:
    for name in ('ap/0/csi', 'positions', 'time_s'): f[name].resize(0, axis=0)" "$work/empty.h5"
refused 1 "no rows" "$csipos" features --in "$work/empty.h5" --out "$work/x.h5"
refused 1 "no rows" "$csipos" predict --model "$work/g6.ckpt" --in "$work/empty.h5" --out "$work/x.h5"
[[ ! -e "$work/x.h5" && ! -e "$work/x.h5.partial" ]] || fail "an empty input left an output"

# The experiment's report directory always holds one whole run.
exp=(--train "$work/mp/train.h5" --test "$work/mp/test.h5" --suite multi-point --sweep 4 --grid 6 --hidden 32 32 32 32 32
     --batch 32 --threads 2)
"$csipos" experiment "${exp[@]}" --epochs 2 --out "$work/exp" >/dev/null 2>&1 || fail "experiment"
report=$(cd "$work/exp" && find . -type f -print0 | sort -z | xargs -0 md5sum)
grep -q '"train": "'"$work"'/mp/train.h5"' "$work/exp/config.json" || fail "config.json names the inputs: $(head -3 "$work/exp/config.json")"
# Killed during training: the old report stays, byte for byte.
"$csipos" experiment "${exp[@]}" --epochs 200 --out "$work/exp" > /dev/null 2>&1 &
pid=$!
for _ in $(seq 400); do [[ -e "$work/.exp.partial/config.json" ]] && break; sleep 0.05; done
[[ -e "$work/.exp.partial/config.json" ]] || fail "the second experiment never started"
sleep 0.5
kill -TERM "$pid"
set +e; wait "$pid"; rc=$?; set -e
[[ $rc -eq 143 ]] || fail "SIGTERM: status $rc"
[[ "$(cd "$work/exp" && find . -type f -print0 | sort -z | xargs -0 md5sum)" == "$report" ]] || fail "an interrupted experiment changed the report"
[[ ! -e "$work/.exp.partial" && ! -e "$work/.exp.lock" ]] || fail "SIGTERM left files beside the report: $(ls -a "$work")"
# The next run clears what a killed one (SIGKILL: no handler) left and replaces the report whole.
"$csipos" experiment "${exp[@]}" --epochs 200 --out "$work/exp" > /dev/null 2>&1 &
pid=$!
for _ in $(seq 400); do [[ -e "$work/.exp.partial/config.json" ]] && break; sleep 0.05; done
kill -KILL "$pid"
wait "$pid" || true
"$csipos" experiment "${exp[@]}" --epochs 2 --seed 2 --out "$work/exp" >/dev/null 2>&1 || fail "experiment after a kill"
[[ ! -e "$work/.exp.partial" ]] || fail "the staging directory was left"
grep -q '"seed": 2' "$work/exp/config.json" || fail "the new run's config"
ls "$work/exp/plots" | grep -q partial && fail "partial plots"
# A directory that is not a report, or one holding an input, is never replaced.
mkdir -p "$work/home" && echo "years of work" > "$work/home/thesis.tex"
refused 1 "holds 'thesis.tex', which no csipos report wrote" "$csipos" experiment "${exp[@]}" --epochs 2 --out "$work/home"
[[ "$(cat "$work/home/thesis.tex")" == "years of work" ]] || fail "a user's directory changed"
echo "my notes" > "$work/exp/notes.txt"  # added to a report: the report is no longer only csipos's
refused 1 "holds 'notes.txt'" "$csipos" experiment "${exp[@]}" --epochs 2 --out "$work/exp"
rm "$work/exp/notes.txt"
printf '1,1\n2,2\n1,2\n' > "$work/exp/grid.csv"
exp_grid_file=("${exp[@]:0:8}" "${exp[@]:10}")  # without --grid 6: the file is the grid
refused 1 "grid.csv' lies inside" "$csipos" experiment "${exp_grid_file[@]}" --epochs 2 --grid-file "$work/exp/grid.csv" --out "$work/exp"
rm "$work/exp/grid.csv"
# An input inside the report directory (its own simulated data) would be deleted by the swap.
"$csipos" experiment --scenario livingroom-multipoint --train-rows 200 --test-rows 40 --suite multi-point --grid 6 \
  "${small[@]}" --out "$work/sim" >/dev/null 2>&1 || fail "experiment on a scenario"
refused 1 "lies inside '$work/sim'" "$csipos" experiment --train "$work/sim/data/train.h5" --test "$work/mp/test.h5" \
  --suite multi-point --out "$work/sim" "${small[@]}"
# A quote in the report's path: the plots are drawn all the same.
"$csipos" experiment "${exp[@]}" --epochs 1 --out "$work/bob's report" >/dev/null 2>&1 || fail "a quote in --out"
if command -v gnuplot > /dev/null; then
  [[ -s "$work/bob's report/plots/cdf-multi-point.png" ]] || fail "no plots under a path with a quote"
fi
# plots.gp redraws from anywhere.
if command -v gnuplot > /dev/null; then
  rm "$work/exp/plots/cdf-multi-point.png"
  (cd / && gnuplot "$work/exp/plots/plots.gp" 2>/dev/null)
  [[ -s "$work/exp/plots/cdf-multi-point.png" ]] || fail "plots.gp did not redraw from /"
fi
# Every persisted header is checksummed with its arrays: one digit changed in an attribute or a
# value of a predictions or NN fusion weights file is a damaged file, not other data (features
# files: tests/unit/io/feature_file_test.cpp).
"$csipos" predict --model "$work/g6.ckpt" --in "$work/lab/train.h5" --out "$work/p6-train.h5" >/dev/null
"$csipos" fuse --method nn --pred "$work/p6.h5" --fit-pred "$work/p6-train.h5" --fit-truth "$work/lab/train.h5" --epochs 1 \
  --save-weights "$work/nn.h5" --out "$work/fused-nn.h5" >/dev/null
/usr/bin/python3 - "$work" <<'PY'
import shutil, sys
import h5py, numpy as np
w = sys.argv[1]
for name, attr, array in [("p6.h5", "method", "positions_est"), ("nn.h5", "source", "weights")]:
    for part in ("attr", "array"):
        bad = f"{w}/bad-{part}-{name}"
        shutil.copy(f"{w}/{name}", bad)
        with h5py.File(bad, "r+") as f:
            if part == "attr":
                v = f.attrs[attr]
                f.attrs[attr] = (v + 1) if not isinstance(v, (str, bytes)) else (v.decode() if isinstance(v, bytes) else v) + "x"
            else:
                d = f[array]
                x = d[()]
                x.flat[3] = np.nextafter(x.flat[3], np.inf)  # the smallest change there is
                d[...] = x
PY
refused 1 "bad-attr-p6.h5': its attributes or arrays do not match their checksum (xxh3_64): the file is damaged" \
  "$csipos" evaluate --pred "$work/bad-attr-p6.h5" --truth "$work/lab/test.h5"
refused 1 "bad-array-p6.h5': its attributes or arrays do not match their checksum" "$csipos" evaluate --pred "$work/bad-array-p6.h5" --truth "$work/lab/test.h5"
refused 1 "bad-attr-nn.h5': its attributes or arrays do not match their checksum" \
  "$csipos" fusion-service --site lab --method nn --nn-weights "$work/bad-attr-nn.h5" --port 1
refused 1 "bad-array-nn.h5': its attributes or arrays do not match their checksum" \
  "$csipos" fusion-service --site lab --method nn --nn-weights "$work/bad-array-nn.h5" --port 1
# A damaged TorchScript part of a checkpoint's LibTorch archive: one line, not the parser's dump.
/usr/bin/python3 - "$work/g6.ckpt" "$work/bad-code.ckpt" <<'PY'
import shutil, sys
import h5py
shutil.copy(sys.argv[1], sys.argv[2])
with h5py.File(sys.argv[2], "r+") as f:
    a = f["torch_archive"][()]
    at = a.tobytes().find(b"archive/code/__torch__.py") + 100
    a[at:at + 5] = ord("#")
    f["torch_archive"][...] = a
PY
refused 1 "bad-code.ckpt': its LibTorch archive is not readable (" \
  "$csipos" predict --model "$work/bad-code.ckpt" --in "$work/lab/test.h5" --out "$work/x.h5"
echo "cli_data_safety: ok"
