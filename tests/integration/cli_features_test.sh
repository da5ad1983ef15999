#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# csipos features on a simulated dataset: shapes, attributes, per-TX and stacked layouts, and a
# clear error for bad options.
set -euo pipefail
csipos=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
"$csipos" simulate --scenario livingroom-multipoint --out "$work" --train 70 --test 10 >/dev/null 2>&1

"$csipos" features --in "$work/train.h5" --out "$work/f.h5" > "$work/out.txt" 2>/dev/null
grep -q "wrote 70 rows x 4096 features (autocorr, delay ls, C = 64)" "$work/out.txt" || fail "summary: $(cat "$work/out.txt")"
"$csipos" features --in "$work/train.h5" --out "$work/ptx.h5" --per-tx --ap 1 --type autocorr-freq >/dev/null 2>&1
"$csipos" features --in "$work/train.h5" --out "$work/ptx-named.h5" --per-tx --ap AP2 --type autocorr-freq >/dev/null 2>&1
"$csipos" features --in "$work/train.h5" --out "$work/all.h5" --ap all --compact >/dev/null 2>&1
"$csipos" features --in "$work/train.h5" --out "$work/bs.h5" --type beamspace --delay ifft >/dev/null 2>&1
/usr/bin/python3 - "$work" <<'PY'
import sys, h5py, numpy as np
w = sys.argv[1]
with h5py.File(f"{w}/f.h5") as f:
    assert f["features"].shape == (70, 4096) and f["features"].dtype == np.float32
    assert f["positions"].shape == (70, 2)
    a = dict(f.attrs)
    assert a["type"] == "autocorr" and a["delay"] == "ls" and a["cp_length"] == 64
    assert a["num_rx"] == 4 and a["num_tx"] == 2 and a["ap"] == 0
    assert np.allclose(np.linalg.norm(f["features"][:], axis=1), 1, atol=1e-5)
with h5py.File(f"{w}/ptx.h5") as f:
    x = f["features"][:]
    assert x.shape == (70, 2, 2048) and f.attrs["ap"] == 1
    assert np.allclose(np.linalg.norm(x, axis=2), 1, atol=1e-5)
with h5py.File(f"{w}/ptx-named.h5") as f:  # the AP by its name is the AP at its index
    assert f.attrs["ap"] == 1 and np.array_equal(f["features"][:], x)
with h5py.File(f"{w}/all.h5") as f:
    assert f["features"].shape == (70, 2 * 2 * 1024) and f.attrs["ap"] == -1
with h5py.File(f"{w}/bs.h5") as f:
    assert f["features"].shape == (70, 512) and f.attrs["type"] == "beamspace"
with h5py.File(f"{w}/train.h5") as d, h5py.File(f"{w}/f.h5") as f:
    assert np.array_equal(d["positions"][:], f["positions"][:])
print("features files ok")
PY
set +e
"$csipos" features --in "$work/train.h5" --out "$work/x.h5" --ap 5 2> "$work/err.txt"; rc=$?
set -e
[[ $rc -ne 0 ]] && grep -q "'$work/train.h5' has APs 'AP1', 'AP2'" "$work/err.txt" || fail "bad --ap: $(cat "$work/err.txt")"
set +e
"$csipos" features --in "$work/train.h5" --out "$work/x.h5" --type beamspace --compact 2> "$work/err.txt"; rc=$?
set -e
[[ $rc -ne 0 ]] && grep -q "compact applies to autocorr" "$work/err.txt" || fail "beamspace compact: $(cat "$work/err.txt")"
[[ ! -e "$work/x.h5" && ! -e "$work/x.h5.partial" ]] || fail "error left a file"
echo "cli_features: ok"
