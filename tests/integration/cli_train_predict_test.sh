#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# train -> predict -> evaluate on a tiny simulated dataset; checkpoint mismatch and bad options
# give one clear line and a non-zero exit.
set -euo pipefail
csipos=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
"$csipos" simulate --scenario lab-los --out "$work/lab" --train 600 --test 100 >/dev/null 2>&1
"$csipos" simulate --scenario livingroom-multipoint --out "$work/mp" --train 200 --test 50 >/dev/null 2>&1
small=(--hidden 64 64 32 32 32 --epochs 3 --batch 32 --grid 6 --threads 2 --quiet)

"$csipos" train --train "$work/lab/train.h5" --out "$work/m.ckpt" "${small[@]}" > "$work/train.txt" 2>&1
grep -q "on 540 rows (0 for validation).*the last epoch (3) kept" "$work/train.txt" || fail "train summary: $(cat "$work/train.txt")"
# A tenth of the rows held back, the last 3 of each of 20 stretches of 30, and the map's
# covariance calibrated on them.
grep -qE "^calibration: 60 held-back rows \(the last ~3 rows of each of 20 stretches of the file \(dataset rows 27 to 599\)\); the maps' 50 / 90 / 95 % ellipses held [0-9.]+ / [0-9.]+ / [0-9.]+ %; covariance x [0-9.e+-]+ \(its ellipses [0-9. /]+%\); calibrated ellipses x [0-9.e+-]+ / [0-9.e+-]+ / [0-9.e+-]+ of the map's: " \
  "$work/train.txt" || fail "calibration line: $(cat "$work/train.txt")"
"$csipos" train --train "$work/lab/train.h5" --out "$work/h.ckpt" --val-fraction 0.2 "${small[@]}" > "$work/h.txt" 2>&1
grep -q "(108 for validation).*best epoch [1-3] with validation mean error" "$work/h.txt" || fail "hold-out summary: $(cat "$work/h.txt")"
"$csipos" predict --model "$work/m.ckpt" --in "$work/lab/test.h5" --out "$work/pred.h5" > "$work/p.txt"
grep -q "predicted 100 rows.*variances calibrated x " "$work/p.txt" || fail "predict: $(cat "$work/p.txt")"
"$csipos" predict --model "$work/m.ckpt" --in "$work/lab/test.h5" --out "$work/raw.h5" --raw-covariance > "$work/raw.txt"
grep -q "the maps' raw variances" "$work/raw.txt" || fail "predict --raw-covariance: $(cat "$work/raw.txt")"
/usr/bin/python3 - "$work" <<'PY'
import sys, h5py, numpy as np
w = sys.argv[1]
with h5py.File(f"{w}/pred.h5") as c, h5py.File(f"{w}/raw.h5") as r:
    s = c.attrs["variance_scale"]
    assert "variance_scale" not in r.attrs and s > 0
    assert np.allclose(c["variance"][:], s * r["variance"][:], rtol=1e-12), "calibrated = scale x raw"
    assert np.array_equal(c["positions_est"][:], r["positions_est"][:])
PY
"$csipos" evaluate --pred "$work/pred.h5" --truth "$work/lab/test.h5" --json "$work/e.json" > "$work/e.txt"
grep -qE "n = 100  mean [0-9.]+ cm  median [0-9.]+ cm  95th percentile [0-9.]+ cm" "$work/e.txt" || fail "evaluate: $(cat "$work/e.txt")"
grep -qE "^covariance: the 50 / 90 / 95 % ellipses hold [0-9.]+ / [0-9.]+ / [0-9.]+ % of the true positions; mean log-likelihood -?[0-9.]+; median 95 % ellipse area [0-9.]+ cm²$" \
  "$work/e.txt" || fail "evaluate's coverage line: $(cat "$work/e.txt")"
/usr/bin/python3 - "$work" <<'PY'
import json, sys, h5py, numpy as np
w = sys.argv[1]
e = json.load(open(f"{w}/e.json"))
assert set(["n", "mean_m", "median_m", "p95_m"]) <= set(e) and e["n"] == 100
with h5py.File(f"{w}/pred.h5") as f:
    p = f["probmaps"][:]
    assert p.shape == (100, 36) and np.allclose(p.sum(1), 1, atol=1e-4) and (p >= 0).all()
    g = f["grid_points"][:]
    assert np.allclose(p @ g, f["positions_est"][:], atol=1e-5)
    assert f["variance"].shape == (100, 2) and (f["variance"][:] >= 0).all()
with h5py.File(f"{w}/lab/test.h5") as t, h5py.File(f"{w}/pred.h5") as f:
    err = np.linalg.norm(t["positions"][:][f["source_row"][:]] - f["positions_est"][:], axis=1)
    assert abs(err.mean() - e["mean_m"]) < 1e-9, (err.mean(), e["mean_m"])
    # Coverage by NumPy: squared Mahalanobis distances against the chi-square(2) quantiles
    # -2 ln(1 - p), the log-likelihood of the diagonal Gaussian, the 95 % ellipse's median area.
    d = t["positions"][:][f["source_row"][:]] - f["positions_est"][:]
    v = f["variance"][:]
    m2 = (d * d / v).sum(1)
    c = e["coverage"]
    assert c["nominal"] == [0.5, 0.9, 0.95]
    for p_nominal, got in zip(c["nominal"], c["covered"]):
        assert abs((m2 <= -2 * np.log(1 - p_nominal)).mean() - got) < 1e-12, (p_nominal, got)
    ll = (-0.5 * (m2 + np.log(v).sum(1) + 2 * np.log(2 * np.pi))).mean()
    assert abs(ll - c["mean_log_likelihood"]) < 1e-9 * max(1, abs(ll)), (ll, c["mean_log_likelihood"])
    area = np.median(np.pi * -2 * np.log(0.05) * np.sqrt(v.prod(1)))
    assert abs(area - c["median_area_95"]) < 1e-12 + 1e-9 * area, (area, c["median_area_95"])
print("train/predict/evaluate files ok")
PY
# A predictions file whose variance is negative states no covariance: refused, naming the row
# (a file of another tool, without csipos's checksum, which would refuse the edit first).
/usr/bin/python3 - "$work" <<'PY'
import shutil, sys, h5py
w = sys.argv[1]
shutil.copy(f"{w}/pred.h5", f"{w}/badvar.h5")
with h5py.File(f"{w}/badvar.h5", "a") as f:
    v = f["variance"][:]
    v[3, 1] = -1.0
    f["variance"][...] = v
    del f.attrs["xxh3_64"]
PY
if out=$("$csipos" evaluate --pred "$work/badvar.h5" --truth "$work/lab/test.h5" 2>&1); then fail "evaluate took a negative variance"; fi
[[ "$out" == *"'$work/badvar.h5' row 3 has variance -1 on axis 1; a variance is finite and >= 0"* ]] ||
  fail "negative variance: $out"

# Coordinates model and per-TX features.
"$csipos" train --train "$work/lab/train.h5" --out "$work/c.ckpt" --output coords --tx 1 --features autocorr "${small[@]}" >/dev/null 2>&1
"$csipos" predict --model "$work/c.ckpt" --in "$work/lab/test.h5" --out "$work/c.h5" >/dev/null
"$csipos" evaluate --pred "$work/c.h5" --truth "$work/lab/test.h5" | grep -q "1 NN, AP1 TX2" || fail "coords method label"

# A model trained on AP 0 of a 2-AP dataset cannot read a dataset without it, and a model is
# not a dataset.
"$csipos" train --train "$work/mp/train.h5" --out "$work/mp.ckpt" --ap 1 "${small[@]}" >/dev/null 2>&1
set +e
"$csipos" predict --model "$work/mp.ckpt" --in "$work/lab/test.h5" --out "$work/x.h5" 2> "$work/err.txt"; rc=$?
set -e
[[ $rc -ne 0 ]] && grep -q "AP 'AP2' does not exist: '$work/lab/test.h5' has APs 'AP1'" "$work/err.txt" || fail "mismatch: $(cat "$work/err.txt")"
[[ ! -e "$work/x.h5" ]] || fail "a failed predict wrote output"
set +e
"$csipos" predict --model "$work/lab/test.h5" --in "$work/lab/test.h5" --out "$work/x.h5" 2> "$work/err.txt"; rc=$?
set -e
[[ $rc -ne 0 ]] && grep -q "not a csipos checkpoint" "$work/err.txt" || fail "not a checkpoint: $(cat "$work/err.txt")"
set +e
"$csipos" train --train "$work/lab/train.h5" --out "$work/y.ckpt" --tx 5 "${small[@]}" 2> "$work/err.txt"; rc=$?
set -e
[[ $rc -ne 0 ]] && grep -q "TX antenna 5 does not exist" "$work/err.txt" || fail "bad tx: $(cat "$work/err.txt")"
# All rows trained (no validation split): the last epoch is kept and the checkpoint loads.
"$csipos" train --train "$work/lab/train.h5" --out "$work/v.ckpt" --val-fraction 0 "${small[@]}" > "$work/v.txt" 2>&1
grep -q "(0 for validation).*no validation rows, the last epoch (3) kept" "$work/v.txt" || fail "no-validation summary: $(cat "$work/v.txt")"
grep -q "nan" "$work/v.txt" && fail "a NaN in the no-validation output: $(cat "$work/v.txt")"
"$csipos" predict --model "$work/v.ckpt" --in "$work/lab/test.h5" --out "$work/v.h5" >/dev/null || fail "predict after --val-fraction 0"

# Augmentation: trains, predicts like any model; a bad strength is refused before any work.
"$csipos" train --train "$work/lab/train.h5" --out "$work/a.ckpt" --augment --augment-gain-db 2 "${small[@]}" \
  > "$work/aug.txt" 2>&1 || fail "augmented training: $(tail -3 "$work/aug.txt")"
"$csipos" predict --model "$work/a.ckpt" --in "$work/lab/test.h5" --out "$work/a.h5" >/dev/null
"$csipos" evaluate --pred "$work/a.h5" --truth "$work/lab/test.h5" | grep -q "mean" || fail "augmented model evaluate"
set +e
"$csipos" train --train "$work/lab/train.h5" --out "$work/y.ckpt" --augment --augment-snr-db 120 "${small[@]}" 2> "$work/err.txt"; rc=$?
set -e
[[ $rc -ne 0 ]] && grep -q "augment-snr-db: value 120; must be in \[0, 80\]" "$work/err.txt" || fail "bad augmentation: $(cat "$work/err.txt")"
[[ ! -e "$work/y.ckpt" ]] || fail "a refused training wrote a checkpoint"

# A user's files are safe: an output naming an input is refused before any work, the input is
# byte-identical afterwards; data from different datasets is not combined silently.
refused() {  # rc, fragment, command...
  local want_rc=$1 want=$2; shift 2
  set +e; "$@" > /dev/null 2> "$work/err.txt"; local rc=$?; set -e
  [[ $rc -eq $want_rc ]] || fail "'$*' exited $rc, not $want_rc: $(cat "$work/err.txt")"
  grep -qF -- "$want" "$work/err.txt" || fail "'$*': expected '$want', got: $(cat "$work/err.txt")"
}
cp "$work/lab/test.h5" "$work/x.h5"
sums=$(md5sum "$work/x.h5" "$work/m.ckpt" "$work/lab/test.h5" "$work/lab/train.h5" "$work/pred.h5")
refused 1 "'$work/x.h5' is also an input" "$csipos" features --in "$work/x.h5" --out "$work/x.h5"
refused 1 "is also an input" "$csipos" predict --model "$work/m.ckpt" --in "$work/x.h5" --out "$work/m.ckpt"
refused 1 "is also an input" "$csipos" predict --model "$work/m.ckpt" --in "$work/x.h5" --out "$work/../$(basename "$work")/x.h5"
refused 1 "is also an input" "$csipos" train --train "$work/lab/train.h5" --out "$work/lab/train.h5" "${small[@]}"
refused 1 "is also an input" "$csipos" evaluate --pred "$work/pred.h5" --truth "$work/lab/test.h5" --json "$work/lab/test.h5"
refused 1 "is also an input" "$csipos" fuse --method avg --pred "$work/pred.h5" --pred "$work/a.h5" --out "$work/pred.h5"
[[ "$(md5sum "$work/x.h5" "$work/m.ckpt" "$work/lab/test.h5" "$work/lab/train.h5" "$work/pred.h5")" == "$sums" ]] \
  || fail "an input changed"
start=$(date +%s)
refused 1 "directory '$work/nodir' does not exist" "$csipos" train --train "$work/lab/train.h5" --out "$work/nodir/m.ckpt" "${small[@]}"
(( $(date +%s) - start < 5 )) || fail "a bad --out was noticed only after training"
refused 2 "--threads 1000: must be in [1," "$csipos" predict --model "$work/m.ckpt" --in "$work/x.h5" --out "$work/t.h5" --threads 1000
# Predictions on the training set are not predictions on the test set.
"$csipos" predict --model "$work/m.ckpt" --in "$work/lab/train.h5" --out "$work/ptrain.h5" >/dev/null
refused 1 "was predicted on '$work/lab/train.h5'" "$csipos" evaluate --pred "$work/ptrain.h5" --truth "$work/lab/test.h5"
"$csipos" evaluate --pred "$work/ptrain.h5" --truth "$work/lab/train.h5" >/dev/null || fail "evaluate on its own dataset"
"$csipos" evaluate --pred "$work/pred.h5" --truth "$work/x.h5" >/dev/null || fail "a copy of the test set is the same data"
refused 1 "(different data); --allow-mismatch" "$csipos" fuse --method avg --pred "$work/pred.h5" --pred "$work/ptrain.h5" --out "$work/f.h5"
"$csipos" fuse --method avg --pred "$work/pred.h5" --pred "$work/ptrain.h5" --out "$work/f.h5" --allow-mismatch >/dev/null \
  || fail "--allow-mismatch"
# A damaged checkpoint is refused on load: bytes of the largest weight record overwritten with
# NaNs, or with finite values (caught by the weights' checksum).
/usr/bin/python3 - "$work" <<'PY'
import sys, zipfile
w = sys.argv[1]
data = bytearray(open(f"{w}/m.ckpt", "rb").read())
big = max((i for i in zipfile.ZipFile(f"{w}/m.ckpt").infolist() if "/data/" in i.filename), key=lambda i: i.file_size)
n = int.from_bytes(data[big.header_offset + 26:big.header_offset + 28], "little")
e = int.from_bytes(data[big.header_offset + 28:big.header_offset + 30], "little")
start = big.header_offset + 30 + n + e + 64
for name, fill in (("nan", b"\xff\xff\xff\x7f" * 4), ("finite", b"\x00\x00\x80\x3f" * 4)):
    d = bytearray(data)
    d[start:start + 16] = fill
    open(f"{w}/{name}.ckpt", "wb").write(d)
PY
refused 1 "are not finite (NaN or Inf); the checkpoint is damaged" "$csipos" predict --model "$work/nan.ckpt" --in "$work/x.h5" --out "$work/n.h5"
refused 1 "do not match their checksum" "$csipos" predict --model "$work/finite.ckpt" --in "$work/x.h5" --out "$work/n.h5"
[[ ! -e "$work/n.h5" ]] || fail "a refused checkpoint wrote predictions"
echo "cli_train_predict: ok"
