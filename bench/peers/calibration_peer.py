#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Calibration peer of `csipos train`'s covariance calibration, in NumPy: on the held-back rows of
a training file (the checkpoint's calibration.rows, [first, end) ranges), the minimax variance
scale and each level's split-conformal scale; then the coverage of the raw, the calibrated
Gaussian and the calibrated ellipses on a test file. Prints one JSON object with the peer's
figures beside the checkpoint's.

  calibration_peer.py --model m.ckpt --train-pred ptrain.h5 --train train.h5 --test-pred ptest.h5 --test test.h5
(both predictions files written with `csipos predict --raw-covariance`)"""
import argparse
import json

import h5py
import numpy as np

LEVELS = np.array([0.5, 0.9, 0.95])


def chi2_quantiles(dims):
    if dims != 2:
        raise SystemExit("calibration_peer.py: 2-D positions only")
    return -2.0 * np.log1p(-LEVELS)


def m2_of(pred, data, ranges=None):
    with h5py.File(pred) as f, h5py.File(data) as t:
        rows = f["source_row"][:]
        est, var = f["positions_est"][:], f["variance"][:]
        truth = t["positions"][:][rows][:, : est.shape[1]]
    keep = np.ones(len(rows), bool)
    if ranges is not None:  # the held-back rows: inside one of the ranges
        r = np.asarray(ranges, np.int64).reshape(-1, 2)
        keep = ((rows[:, None] >= r[None, :, 0]) & (rows[:, None] < r[None, :, 1])).any(1)
    e = est[keep] - truth[keep]
    with np.errstate(divide="ignore"):
        return np.where(var[keep] > 0, e * e / var[keep], np.inf).sum(1)


def covered(m2, radii):
    return [float((m2 <= r).mean()) for r in radii]


def fit(m2, q):
    m2 = np.sort(m2)
    cand = np.sort((m2[np.isfinite(m2) & (m2 > 0)][:, None] / q[None, :]).ravel())
    # Coverage at every candidate scale for every level at once: searchsorted on the sorted distances.
    cov = np.stack([np.searchsorted(m2, cand * qk, side="right") / len(m2) for qk in q], 1)
    gap = np.abs(cov - LEVELS[None, :]).max(1)
    scale = cand[np.argmin(gap)]  # first minimum: the smallest such scale
    rank = np.minimum(len(m2), np.ceil((len(m2) + 1) * LEVELS).astype(int))
    levels = m2[rank - 1] / q
    return float(scale), levels


def main():
    a = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    for k in ["model", "train-pred", "train", "test-pred", "test"]:
        a.add_argument("--" + k, required=True)
    o = a.parse_args()
    with h5py.File(o.model) as f:
        meta = json.loads(bytes(f["metadata"][:]).decode())
    cal = meta["calibration"]
    if cal["num_rows"] == 0:
        raise SystemExit(f"calibration_peer.py: '{o.model}' has no calibration")
    q = chi2_quantiles(2)
    held = m2_of(o.train_pred, o.train, cal["rows"])
    scale, levels = fit(held, q)
    test = m2_of(o.test_pred, o.test)
    print(json.dumps({
        "held_rows": int(len(held)),
        "peer": {"variance_scale": scale, "level_scales": levels.tolist()},
        "csipos": {"variance_scale": cal["variance_scale"], "level_scales": cal["level_scales"]},
        "test_rows": int(len(test)),
        "test_raw": covered(test, q),
        "test_gaussian": covered(test, scale * q),
        "test_calibrated": covered(test, levels * q),
    }))


if __name__ == "__main__":
    main()
