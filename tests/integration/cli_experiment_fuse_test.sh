#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# fuse: each method against its closed form on real predictions; experiment: a tiny run of
# every suite produces every file, and results.json meets the DESIGN section 8 contract.
set -euo pipefail
csipos=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
"$csipos" simulate --scenario livingroom-multipoint --out "$work/mp" --train 400 --test 60 >/dev/null 2>&1
small=(--hidden 32 32 16 16 16 --epochs 2 --batch 32 --grid 6 --threads 2)

for b in 0 1; do
  "$csipos" train --train "$work/mp/train.h5" --out "$work/ap$b.ckpt" --ap $b --tx 0 --calibration-fraction 0.2 --quiet "${small[@]}" >/dev/null 2>&1
  "$csipos" predict --model "$work/ap$b.ckpt" --in "$work/mp/test.h5" --out "$work/ap$b.h5" >/dev/null
  "$csipos" predict --model "$work/ap$b.ckpt" --in "$work/mp/train.h5" --out "$work/ap$b-train.h5" >/dev/null
done
for m in avg prob gauss gauss-full; do
  "$csipos" fuse --method $m --pred "$work/ap0.h5" --pred "$work/ap1.h5" --out "$work/$m.h5" > "$work/$m.txt"
done
"$csipos" fuse --method prob --refine 3 --pred "$work/ap0.h5" --pred "$work/ap1.h5" --out "$work/prob3.h5" > "$work/prob3.txt"
# Two files as members of one ensemble: one mean map, fused alone (conflation of one map is itself).
"$csipos" fuse --method prob --members 2 --pred "$work/ap0.h5" --pred "$work/ap1.h5" --out "$work/ens.h5" > "$work/ens.txt"
set +e
"$csipos" fuse --method prob --members 2 --pred "$work/ap0.h5" --out "$work/x.h5" 2> "$work/err.txt"; rc=$?
set -e
[[ $rc -ne 0 ]] && grep -q "1 --pred files do not form groups of 2" "$work/err.txt" || fail "members: $(cat "$work/err.txt")"
"$csipos" fuse --method nn --pred "$work/ap0.h5" --pred "$work/ap1.h5" --out "$work/nn.h5" \
  --fit-pred "$work/ap0-train.h5" --fit-pred "$work/ap1-train.h5" --fit-truth "$work/mp/train.h5" --epochs 5 > "$work/nn.txt"
grep -q "8 reals per sample" "$work/gauss.txt" && grep -q "72 reals per sample" "$work/prob.txt" \
  && grep -q "10 reals per sample" "$work/gauss-full.txt" && grep -q "512 reals per sample" "$work/prob3.txt" || fail "transfer sizes"
grep -q "nn fusion: trained on 360 rows for 5 epochs.*on 40 held-out rows .* kept epoch [0-5]" "$work/nn.txt" || fail "nn fusion summary: $(cat "$work/nn.txt")"
"$csipos" evaluate --pred "$work/gauss.h5" --truth "$work/mp/test.h5" | grep -q "2 NN, Gaussian conflation" || fail "label"
/usr/bin/python3 - "$work" <<'PY'
import sys, h5py, numpy as np
w = sys.argv[1]
a, b = h5py.File(f"{w}/ap0.h5"), h5py.File(f"{w}/ap1.h5")
assert (a["source_row"][:] == b["source_row"][:]).all()
mu = np.stack([a["positions_est"][:], b["positions_est"][:]])
var = np.maximum(np.stack([a["variance"][:], b["variance"][:]]), 1e-6)
with h5py.File(f"{w}/avg.h5") as f:
    assert np.allclose(f["positions_est"][:], mu.mean(0), atol=1e-12)
with h5py.File(f"{w}/gauss.h5") as f:
    x = (mu / var).sum(0) / (1 / var).sum(0)
    assert np.allclose(f["positions_est"][:], x, atol=1e-9)
    assert np.allclose(f["variance"][:], 1 / (1 / var).sum(0), rtol=1e-9)
with h5py.File(f"{w}/prob.h5") as f:
    p = a["probmaps"][:].astype(np.float64) * b["probmaps"][:]
    p /= p.sum(1, keepdims=True)
    assert np.allclose(f["probmaps"][:], p, atol=1e-6)
    assert np.allclose(f["positions_est"][:], p @ a["grid_points"][:], atol=1e-5)
with h5py.File(f"{w}/nn.h5") as f:
    assert f["positions_est"].shape == mu.shape[1:] and np.isfinite(f["positions_est"][:]).all()
# Full-covariance Gaussian conflation: each map's covariance from the map times the file's
# calibration (its variance_scale), floored by 1e-6 I.
g = a["grid_points"][:]
def cov(f):
    p = f["probmaps"][:].astype(np.float64)
    e = g[None, :, :] - (p @ g)[:, None, :]
    return f.attrs["variance_scale"] * np.einsum("nk,nki,nkj->nij", p, e, e) + 1e-6 * np.eye(2)
P = np.linalg.inv(cov(a)) + np.linalg.inv(cov(b))
h = np.einsum("nij,nj->ni", np.linalg.inv(cov(a)), a["positions_est"][:]) + \
    np.einsum("nij,nj->ni", np.linalg.inv(cov(b)), b["positions_est"][:])
with h5py.File(f"{w}/gauss-full.h5") as f:
    assert np.allclose(f["positions_est"][:], np.linalg.solve(P, h[..., None])[..., 0], atol=1e-7)
# Refined conflation: each 6 x 6 map spread onto 16 x 16 by mass-preserving tents (each point's
# value divided by its tent's sum over the fine points), then the product.
u = np.linspace(0, 5, 16); i = np.minimum(u.astype(int), 4); t = u - i
W = np.zeros((16, 6)); W[np.arange(16), i] += 1 - t; W[np.arange(16), i + 1] += t
tent = W.sum(0)
def refine(p):
    p = p.reshape(-1, 6, 6).astype(np.float64) / np.outer(tent, tent)[None]
    q = p[:, i, :] * (1 - t)[None, :, None] + p[:, i + 1, :] * t[None, :, None]
    q = q[:, :, i] * (1 - t)[None, None, :] + q[:, :, i + 1] * t[None, None, :]
    q = q.reshape(len(p), -1)
    return q / q.sum(1, keepdims=True)
with h5py.File(f"{w}/ens.h5") as f:
    m = (a["probmaps"][:].astype(np.float64) + b["probmaps"][:]) / 2
    assert np.allclose(f["probmaps"][:], m / m.sum(1, keepdims=True), atol=1e-6)
    assert np.allclose(f["positions_est"][:], m @ a["grid_points"][:], atol=1e-5)
with h5py.File(f"{w}/prob3.h5") as f:
    p = refine(a["probmaps"][:]) * refine(b["probmaps"][:])
    p /= p.sum(1, keepdims=True)
    assert f["grid_points"].shape == (256, 2)
    assert np.allclose(f["probmaps"][:], p, atol=1e-6)
    assert np.allclose(f["positions_est"][:], p @ f["grid_points"][:], atol=1e-5)
print("fuse closed forms ok")
PY

# A rule's calibration for the live service: each network's held-back rows of its training set
# (80 of 400: the last 4 of each of 20 stretches), fused alike; the fused file states the
# calibrated covariance, the saved file what the service reads.
for b in 0 1; do
  "$csipos" predict --model "$work/ap$b.ckpt" --in "$work/mp/train.h5" --held-back --out "$work/ap$b-held.h5" > "$work/held$b.txt"
done
grep -q "predicted 80 held-back rows of '$work/mp/train.h5'" "$work/held0.txt" || fail "predict --held-back: $(cat "$work/held0.txt")"
set +e
"$csipos" predict --model "$work/ap0.ckpt" --in "$work/mp/test.h5" --held-back --out "$work/x.h5" 2> "$work/err.txt"; rc=$?
set -e
[[ $rc -ne 0 ]] && grep -q "'$work/mp/test.h5' is not the dataset the model trained on" "$work/err.txt" || fail "held-back of the test set: $(cat "$work/err.txt")"
calibrate=(--calibration-pred "$work/ap0-held.h5" --calibration-pred "$work/ap1-held.h5" --calibration-truth "$work/mp/train.h5")
"$csipos" fuse --method gauss --pred "$work/ap0.h5" --pred "$work/ap1.h5" --out "$work/gauss-cal.h5" "${calibrate[@]}" \
  --save-calibration "$work/gauss-cal.json" > "$work/gauss-cal.txt" || fail "fuse --save-calibration: $(cat "$work/gauss-cal.txt")"
grep -qE "^calibration: 80 held-back rows fused alike; the rule's 50 / 90 / 95 % ellipses held [0-9. /]+%; covariance x [0-9.e+-]+" \
  "$work/gauss-cal.txt" || fail "fuse calibration line: $(cat "$work/gauss-cal.txt")"
/usr/bin/python3 - "$work" <<'PY'
import json, sys, h5py, numpy as np
w = sys.argv[1]
c = json.load(open(f"{w}/gauss-cal.json"))
assert c["format"] == "csipos-fusion-calibration" and c["rule"] == "gauss" and c["inputs_calibrated"] is True, c
assert c["receivers"] == [{"ap": "AP1", "tx": "0"}, {"ap": "AP2", "tx": "0"}], c["receivers"]
k = c["calibration"]
assert k["num_rows"] == 80 and len(k["level_scales"]) == 3 and k["variance_scale"] > 0, k
# The fit by NumPy: the held-back rows fused by Gaussian conflation (per axis), their squared
# Mahalanobis distances; the 95 % level's scale is the ceil(81 x 0.95) = 77th smallest over q.
with h5py.File(f"{w}/ap0-held.h5") as a, h5py.File(f"{w}/ap1-held.h5") as b, h5py.File(f"{w}/mp/train.h5") as t:
    assert a.attrs["held_back"] == 1 and b.attrs["held_back"] == 1
    assert np.array_equal(a["source_row"][:], b["source_row"][:])
    rows = a["source_row"][:]
    assert list(rows[:6]) == [16, 17, 18, 19, 36, 37], rows[:6]
    va, vb = np.maximum(a["variance"][:], 1e-6), np.maximum(b["variance"][:], 1e-6)
    v = 1 / (1 / va + 1 / vb)
    x = v * (a["positions_est"][:] / va + b["positions_est"][:] / vb)
    m2 = np.sort((((t["positions"][:][rows] - x) ** 2) / np.maximum(v, 1e-6)).sum(1))
    q95 = -2 * np.log(0.05)
    assert abs(m2[76] / q95 - k["level_scales"][2]) < 1e-9 * k["level_scales"][2], (m2[76] / q95, k["level_scales"])
with h5py.File(f"{w}/gauss.h5") as u, h5py.File(f"{w}/gauss-cal.h5") as f:
    assert np.isclose(f.attrs["variance_scale"], k["variance_scale"], rtol=1e-12)
    assert np.allclose(f["variance"][:], k["variance_scale"] * np.maximum(u["variance"][:], 1e-6), rtol=1e-12)
    assert np.array_equal(f["positions_est"][:], u["positions_est"][:])
print("rule calibration ok")
PY
for bad in "--method nn|is for the rules on the networks' covariances" \
           "--method gauss --calibration-pred $work/ap0-held.h5|needs --calibration-pred (one per --pred) and --calibration-truth" \
           "--method gauss --calibration-pred $work/ap0-held.h5 --calibration-truth $work/mp/train.h5|--calibration-pred: 1 files for 2 --pred files" \
           "--method gauss --calibration-pred $work/ap1-held.h5 --calibration-pred $work/ap0-held.h5 --calibration-truth $work/mp/train.h5|is AP 'AP2', TX 0, its --pred" \
           "--method gauss --calibration-pred $work/ap0-train.h5 --calibration-pred $work/ap1-train.h5 --calibration-truth $work/mp/train.h5|is not of rows a model held back from training" \
           "--method gauss --members 2 ${calibrate[*]}|--save-calibration: the fusion service fuses single networks' own maps"; do
  args=${bad%%|*}
  want=${bad#*|}
  set +e
  # shellcheck disable=SC2086
  "$csipos" fuse $args --pred "$work/ap0.h5" --pred "$work/ap1.h5" --out "$work/x.h5" --save-calibration "$work/x.json" 2> "$work/err.txt"; rc=$?
  set -e
  [[ $rc -ne 0 ]] && grep -qF -- "$want" "$work/err.txt" || fail "fuse $args: rc $rc, $(cat "$work/err.txt")"
  [[ ! -e "$work/x.h5" && ! -e "$work/x.json" ]] || fail "a refused calibration wrote output ($args)"
done

# Bad input: a coordinate model's predictions cannot be conflated; unknown methods are named.
"$csipos" train --train "$work/mp/train.h5" --out "$work/c.ckpt" --output coords --quiet "${small[@]}" >/dev/null 2>&1
"$csipos" predict --model "$work/c.ckpt" --in "$work/mp/test.h5" --out "$work/c.h5" >/dev/null
set +e
"$csipos" fuse --method prob --pred "$work/ap0.h5" --pred "$work/c.h5" --out "$work/x.h5" 2> "$work/err.txt"; rc=$?
set -e
[[ $rc -ne 0 ]] && grep -q "'$work/c.h5' has no probability maps" "$work/err.txt" || fail "coords input: $(cat "$work/err.txt")"
[[ ! -e "$work/x.h5" ]] || fail "a failed fuse wrote output"
set +e
"$csipos" fuse --method median --pred "$work/ap0.h5" --out "$work/x.h5" 2> "$work/err.txt"; rc=$?
set -e
[[ $rc -ne 0 ]] && grep -q "unknown fusion method 'median'" "$work/err.txt" || fail "bad method: $(cat "$work/err.txt")"

# The experiment runner, every suite, tiny.
start=$(date +%s)
"$csipos" experiment --train "$work/mp/train.h5" --test "$work/mp/test.h5" --out "$work/exp" --suite paper \
  --sweep 4 6 --calibration-fraction 0.2 "${small[@]}" > "$work/exp.txt" 2> "$work/exp.err" || fail "experiment: $(tail -5 "$work/exp.err")"
echo "experiment: $(( $(date +%s) - start )) s"
for f in results.json results.md config.json plots/bars-multi-point-multi-antenna.png plots/cdf-compare.png \
         plots/scatter-multi-antenna.png plots/grid-size.png plots/maps-multi-point.png; do
  [[ -s "$work/exp/$f" ]] || fail "experiment did not write $f"
done
ls "$work/exp" "$work/exp/plots" | grep -q partial && fail "partial files left behind"
# The paper's stated figures beside their rows, the gap explained; the paper's methods and the
# rows beyond it in CDFs of their own.
grep -q "| the paper: mean \[cm\] |" "$work/exp/results.md" && grep -q "^| 4 NN, Gaussian conflation | autocorr | .* | 3.7 |" "$work/exp/results.md" &&
  grep -q "^\*\*Beside the paper.\*\* .*4 NN, Gaussian conflation: .* cm mean here, 3.7 cm in the paper (§V-D, fusion figure (d);" \
    "$work/exp/results.md" && grep -q "^- \*Campaign length.\* Each network here trained on 320 rows of 40 s of survey (its last 80 rows held back to calibrate the covariances)\." "$work/exp/results.md" &&
    grep -q "^Every network: hidden widths .*, .* epochs, batch .* products\.$" "$work/exp/results.md" ||
  fail "the paper's figures in results.md: $(grep -n "paper" "$work/exp/results.md")"
grep -q "^\*\*Covariances against the errors.\*\*" "$work/exp/results.md" &&
  grep -qE "^\| 4 NN, Gaussian conflation \| [0-9.]+ / [0-9.]+ / [0-9.]+ \| [0-9.e+-]+ \| [0-9.]+ / [0-9.]+ / [0-9.]+ \| " "$work/exp/results.md" &&
  grep -q "^\*\*Positions on calibrated covariances.\*\*" "$work/exp/results.md" &&
  [[ -s "$work/exp/plots/reliability-multi-point-multi-antenna.png" ]] ||
  fail "no coverage table or reliability plot: $(grep -n "Covariances" "$work/exp/results.md")"
if grep -q " \* |" "$work/exp/results.md"; then
  [[ -s "$work/exp/plots/cdf-beyond-multi-point-multi-antenna.png" ]] && grep -q "plots/cdf-beyond-multi-point-multi-antenna.png" "$work/exp/results.md" ||
    fail "no CDF of the rows beyond the paper"
fi
/usr/bin/python3 - "$work/exp" <<'PY'
import json, math, sys
d = sys.argv[1]
r = json.load(open(f"{d}/results.json"))
for key, kind in [("scenario", str), ("n_train", int), ("n_test", int), ("grid", list), ("methods", list)]:
    assert isinstance(r[key], kind), key
assert r["n_train"] == 400 and r["n_test"] == 60 and r["grid"] == [6, 6]
assert 38 < r["train_survey_s"] < 41, r["train_survey_s"]  # 400 packets at the preset's 10 per second
assert r["precision"] in ("f32", "bf16") and r["training"]["precision"] == "auto" and len(r["network"]["hidden"]) == 5
names = {(m["suite"], m["name"]) for m in r["methods"]}
# Every map-based method states how its covariance covers its errors; coordinate networks none.
for m in r["methods"]:
    c = m["coverage"]
    if m["suite"] == "compare" and "coordinates" in m["name"]:
        assert c is None, m["name"]
        continue
    assert c is not None, m["name"]
    assert c["nominal"] == [0.5, 0.9, 0.95] and all(0 <= x <= 1 for x in c["covered"]), (m["name"], c)
    assert c["covered"] == sorted(c["covered"]) and c["median_area_95"] > 0, (m["name"], c)
    # The calibration fitted on the 80 held-back rows, and the raw coverage beside it; positions
    # that weigh the covariances also with raw ones in.
    k = m["calibration"]
    assert k["variance_scale"] > 0 and k["raw_coverage"] is not None, (m["name"], k)
    if "NN fusion" not in m["name"]:
        assert k["num_rows"] == 80 and len(k["level_scales"]) == 3, (m["name"], k)
        assert k["gaussian_coverage"] is not None, (m["name"], k)
    else:  # calibrated on every fifth stretch of the held-back rows: 16 of 80 here, fewer than 50
        assert k["num_rows"] == 0 and k["level_scales"] == [], (m["name"], k)
    assert (k["raw_input_mean_m"] is not None) == ("Gaussian conflation" in m["name"] or "tracking" in m["name"]), (m["name"], k)
    # One network: its raw ellipses are its calibrated covariance's over the scale, and its
    # calibrated 95 % ellipses the raw ones times that level's scale (areas scale as s in 2-D).
    if m["name"].startswith("1 NN"):
        raw_area = k["raw_coverage"]["median_area_95"]
        assert math.isclose(k["gaussian_coverage"]["median_area_95"], k["variance_scale"] * raw_area, rel_tol=1e-6), (m["name"], k)
        assert math.isclose(c["median_area_95"], k["level_scales"][2] * raw_area, rel_tol=1e-6), (m["name"], c, k)
assert r["n_held_back"] == 80, r["n_held_back"]
for m in r["methods"]:
    for k in ["mean_m", "median_m", "p95_m", "train_s", "infer_us_per_sample"]:
        assert isinstance(m[k], (int, float)) and math.isfinite(m[k]) and m[k] >= 0, (m["name"], k)
    assert isinstance(m["transfer_reals"], int) and m["transfer_reals"] > 0
    assert m["median_m"] <= m["p95_m"] + 1e-12
expected = [("multi-antenna", "1 NN, AP1 TX1"), ("multi-antenna", "1 NN, AP1 TX2"), ("multi-antenna", "1 NN, stacked features"),
            ("multi-antenna", "2 NN, Gaussian conflation"), ("multi-point", "2 NN, prob. conflation"),
            ("multi-point-multi-antenna", "4 NN, NN fusion"), ("multi-point-multi-antenna", "4 NN, averaging"),
            ("compare", "conventional features, coordinates"), ("compare", "our features, probability map"),
            ("grid-sweep", "K = 4 (16 points)"), ("grid-sweep", "K = 6 (36 points)")]
for e in expected:
    assert e in names, (e, sorted(names))
assert any(m["extra"] and "offset-invariant" in m["name"] for m in r["methods"] if m["suite"] == "multi-point")
assert ("multi-point-multi-antenna", "4 NN, prob. conflation, tempered T = 4") in names
assert ("multi-point", "2 NN, prob. conflation, tempered T = 2") in names
assert ("multi-point", "2 NN, prob. conflation, maps refined x4") in names
assert ("multi-point", "2 NN, Gaussian conflation (full cov.)") in names
g = [m for m in r["methods"] if m["name"] == "4 NN, Gaussian conflation"][0]
assert g["transfer_reals"] == 16, g
md = open(f"{d}/results.md").read()
assert "## multi-point-multi-antenna" in md and "| 4 NN, Gaussian conflation |" in md and "![plots/" in md
# Every plot written is linked exactly once, in its own suite's section.
import os, re
links = re.findall(r"!\[(plots/[^\]]+)\]", md)
written = sorted("plots/" + f for f in os.listdir(f"{d}/plots") if f.endswith(".png"))
assert sorted(links) == written, (sorted(links), written)
for section in md.split("\n## ")[1:]:
    name = section.split("\n", 1)[0]
    for link in re.findall(r"!\[(plots/[^\]]+)\]", section):
        assert link.endswith("-" + name + ".png") or (name == "grid-sweep" and link == "plots/grid-size.png"), (name, link)
png = open(f"{d}/plots/bars-compare.png", "rb").read(8)
assert png == b"\x89PNG\r\n\x1a\n"
print("experiment report ok")
PY
grep -q "report: $work/exp/results.md" "$work/exp.txt" || fail "the user is not told where the report is"
echo "cli_experiment_fuse: ok"
