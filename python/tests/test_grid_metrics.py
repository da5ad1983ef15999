# SPDX-License-Identifier: MIT
"""csipos.Grid, csipos.targets (closed forms: a node's target is one-hot, G p = x inside, the
hull's outside projected or rejected) and the metrics against `csipos evaluate`."""
import json
import os
import subprocess

import h5py
import numpy as np
import pytest

import csipos

CLI = os.environ["CSIPOS_CLI"]


def test_a_regular_grid_is_row_major_over_its_box():
    g = csipos.Grid.regular([0, 0], [2, 1], [3, 2])
    assert len(g) == 6 and g.num_dims == 2 and g.shape == [3, 2]
    assert np.array_equal(g.points, [[0, 0], [0, 1], [1, 0], [1, 1], [2, 0], [2, 1]])
    assert not g.points.flags.writeable
    over = csipos.Grid.over(np.array([[0.5, 0.5], [1.5, 2.5]]), [3], margin=0.5)
    assert np.allclose(over.points[[0, -1]], [[0, 0], [2, 3]])
    with pytest.raises(ValueError, match="one entry per axis"):
        csipos.Grid.regular([0, 0], [2, 1], [3])


def test_targets_put_the_expected_location_on_the_position():
    g = csipos.Grid.regular([0, 0], [3, 3], [4, 4])
    rng = np.random.default_rng(2)
    x = np.vstack([[[1.0, 2.0]], rng.uniform(0, 3, (50, 2)), [[4.0, 1.5]]])
    pmfs, kept, counts = csipos.targets(x, g)
    assert pmfs.dtype == np.float32 and pmfs.shape == (52, 16) and kept.all()
    assert counts == {"inside": 51, "projected": 1, "rejected": 0}
    assert np.array_equal(pmfs[0], np.eye(16, dtype=np.float32)[6])        # the node (1, 2): one-hot
    assert np.allclose(pmfs[:-1].astype(np.float64) @ g.points, x[:-1], atol=1e-6)  # Eq. expectedlocation: G p = x
    assert np.allclose(pmfs[-1].astype(np.float64) @ g.points, [3.0, 1.5], atol=1e-6)  # projected onto the hull
    pmfs, kept, counts = csipos.targets(x, g, outside="reject")
    assert not kept[-1] and not pmfs[-1].any() and counts["rejected"] == 1
    mean, cov = g.moments(pmfs[:-1])
    assert np.allclose(mean, pmfs[:-1].astype(np.float64) @ g.points)
    d = g.points[None] - mean[:, None]
    assert np.allclose(cov, np.einsum("nk,nki,nkj->nij", pmfs[:-1].astype(np.float64), d, d))
    with pytest.raises(ValueError, match=r"positions: must be \[N, 2\]"):
        csipos.targets(np.zeros((3, 3)), g)
    with pytest.raises(ValueError, match="unknown"):
        csipos.targets(x, g, outside="wrap")
    with pytest.raises(TypeError, match="got dtype float64"):
        g.moments(pmfs.astype(np.float64))


def test_summary_equals_csipos_evaluate(tmp_path):
    subprocess.run([CLI, "simulate", "--scenario", "lab-los", "--out", str(tmp_path), "--train", "5", "--test", "60"],
                   check=True, capture_output=True)
    with h5py.File(tmp_path / "test.h5") as f:
        truth = f["positions"][:]
    rows = np.arange(0, 60, 2)
    est = truth[rows] + np.random.default_rng(4).normal(0, 0.2, (len(rows), 2))
    with h5py.File(tmp_path / "p.h5", "w") as f:
        for k, v in dict(format="csipos-predictions", version=1, method="test", model="test", source=str(tmp_path / "test.h5"),
                         source_fingerprint="", num_dropped=0).items():
            f.attrs[k] = v
        f["positions_est"], f["source_row"] = est, rows.astype(np.int64)
        variance = np.full((len(rows), 2), 0.2 ** 2) * np.random.default_rng(5).uniform(0.5, 2, (len(rows), 1))
        f["variance"] = variance
    subprocess.run([CLI, "evaluate", "--pred", str(tmp_path / "p.h5"), "--truth", str(tmp_path / "test.h5"), "--json",
                    str(tmp_path / "e.json")], check=True, capture_output=True)
    expected = json.load(open(tmp_path / "e.json"))
    got = csipos.summary(est, truth[rows], variance=variance)
    assert got["n"] == expected["n"] == 30
    for key in ("mean_m", "median_m", "p95_m"):
        assert got[key] == expected[key], key
    assert list(got["coverage"]["nominal"]) == expected["coverage"]["nominal"] == [0.5, 0.9, 0.95]
    assert list(got["coverage"]["covered"]) == expected["coverage"]["covered"]
    for key in ("mean_log_likelihood", "median_area_95"):
        assert got["coverage"][key] == expected["coverage"][key], key
    assert "coverage" not in csipos.summary(est, truth[rows])
    # Unusable rows (a NaN estimate on any axis, with a NaN variance, as Model.predict marks
    # them) are left out of the coverage as they are of the errors.
    est_nan, var_nan = np.vstack([est, [[np.nan, np.nan], [0.5, np.nan]]]), np.vstack([variance, [[np.nan, np.nan]] * 2])
    truth_nan = np.vstack([truth[rows], [[1.0, 1.0]] * 2])
    with_nan = csipos.summary(est_nan, truth_nan, variance=var_nan)
    assert with_nan["n"] == 30 and with_nan["unusable"] == 2
    assert with_nan["coverage"] == got["coverage"], (with_nan["coverage"], got["coverage"])
    with pytest.raises(ValueError, match=r"variance\[0, 1\]: -1; a variance is finite and >= 0"):
        csipos.summary(est, truth[rows], variance=np.where(np.arange(2) == 1, -1.0, variance))
    assert np.array_equal(csipos.errors(est, truth[rows]), np.linalg.norm(est - truth[rows], axis=1))
    with pytest.raises(ValueError, match="must both be"):
        csipos.summary(est, truth)


def test_a_summary_of_no_rows_states_no_error():
    s = csipos.summary(np.zeros((0, 2)), np.zeros((0, 2)))
    assert s["n"] == 0 and all(np.isnan(s[k]) for k in ("mean_m", "median_m", "p95_m")), s


def test_unusable_rows_are_left_out_of_the_summary_and_counted():
    """Model.predict marks rows it cannot use NaN: the summary is the usable rows' (sorting NaNs in
    gave wrong percentiles), as NumPy's nan-aware statistics give them."""
    rng = np.random.default_rng(0)
    est, truth = rng.normal(size=(100, 2)), np.zeros((100, 2))
    est[::7] = np.nan
    s = csipos.summary(est, truth)
    e = csipos.errors(est, truth)
    assert s["n"] == 85 and s["unusable"] == 15
    assert np.isclose(s["mean_m"], np.nanmean(e)) and np.isclose(s["median_m"], np.nanmedian(e))
    assert np.isclose(s["p95_m"], np.nanpercentile(e, 95))
    with pytest.raises(ValueError, match=r"truth\[0, 1\]: nan; true positions are finite"):
        csipos.summary(np.zeros((2, 2)), np.array([[0.0, np.nan], [0.0, 0.0]]))
    # An infinite estimate is no position (csipos evaluate refuses it), not a usable row of error inf.
    with pytest.raises(ValueError, match=r"estimates\[0, 0\]: inf; an estimate is finite, or NaN for an unusable row"):
        csipos.summary(np.array([[np.inf, 0.0], [1.0, 1.0]]), np.zeros((2, 2)))
    # errors is as strict as summary: NaN estimates are unusable rows (NaN), the rest raises.
    assert np.isnan(csipos.errors(np.array([[np.nan, 0.0]]), np.zeros((1, 2)))).all()
    with pytest.raises(ValueError, match=r"estimates\[0, 0\]: inf"):
        csipos.errors(np.array([[np.inf, 0.0]]), np.zeros((1, 2)))
    with pytest.raises(ValueError, match=r"truth\[0, 1\]: nan; true positions are finite"):
        csipos.errors(np.zeros((1, 2)), np.array([[0.0, np.nan]]))
    with pytest.raises(ValueError, match="epsilon = inf; must be finite and >= 0"):
        csipos.targets(np.zeros((1, 2)), csipos.Grid.regular([0, 0], [1, 1], [3, 3]), epsilon=np.inf)
