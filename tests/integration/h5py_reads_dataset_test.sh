#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The h5py snippet in docs/dataset-format.md reads a simulated dataset, without csipos.
set -euo pipefail
csipos=$1 doc=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$csipos" simulate --scenario livingroom-multipoint --out "$work" --train 50 --test 10 >/dev/null 2>&1
# The snippet is the python block after the marker line.
awk '/<!-- h5py-snippet -->/ {found = 1; next} found && /^```python/ {on = 1; next}
     on && /^```/ {exit} on {print}' "$doc" > "$work/snippet.py"
[[ -s "$work/snippet.py" ]] || { echo "FAIL: no snippet found in $doc" >&2; exit 1; }
cd "$work"
cat >> snippet.py <<'PY'

# Checks on what the snippet read.
assert positions.shape == (50, 2), positions.shape
assert len(csi) == 2 and csi[0].shape == (50, 256, 4, 2), csi[0].shape
assert csi[0].dtype == np.complex64, csi[0].dtype
untrained = np.setdiff1d(np.arange(256), used)
assert np.all(csi[0][:, untrained] == 0) and np.all(np.abs(csi[1][:, used]) > 0)
assert attrs["num_subcarriers"] == 256 and attrs["format"] == "csipos-dataset"
print("h5py_reads_dataset: ok")
PY
/usr/bin/python3 snippet.py train.h5
