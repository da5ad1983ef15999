# SPDX-License-Identifier: MIT
"""csipos.fuse against `csipos fuse` on the same maps (bit-identical), and its argument checks."""
import os
import subprocess

import h5py
import numpy as np
import pytest

import csipos

CLI = os.environ["CSIPOS_CLI"]


def write_predictions(path, maps, grid):
    """A predictions file (docs/training.md) of maps [N, K] on grid [K, D], its moments the maps'."""
    mu = maps.astype(np.float64) @ grid
    var = maps.astype(np.float64) @ grid**2 - mu**2
    with h5py.File(path, "w") as f:
        for k, v in dict(format="csipos-predictions", version=1, method="1 NN, test", model="test", source="test.h5",
                         source_fingerprint="", num_dropped=0).items():
            f.attrs[k] = v
        f["positions_est"], f["variance"], f["probmaps"], f["grid_points"] = mu, var, maps, grid
        f["source_row"] = np.arange(len(maps), dtype=np.int64)
    return mu, var


@pytest.fixture(scope="module")
def two_networks(tmp_path_factory):
    """Two networks' maps of 40 samples on a 6 x 6 grid: sharp and broad, overlapping."""
    d = tmp_path_factory.mktemp("maps")
    g = np.stack(np.meshgrid(np.linspace(0, 2.5, 6), np.linspace(0, 2.5, 6), indexing="ij"), -1).reshape(-1, 2)
    rng = np.random.default_rng(3)
    maps, mus, vars_ = [], [], []
    for b, sharpness in enumerate((8.0, 2.0)):
        m = rng.dirichlet(np.full(36, 1 / sharpness), size=40).astype(np.float32)
        mu, var = write_predictions(d / f"p{b}.h5", m, g)
        maps.append(m), mus.append(mu), vars_.append(var)
    return d, np.stack(maps, 1), np.stack(mus, 1), np.stack(vars_, 1), g


@pytest.mark.parametrize("method,extra", [("avg", []), ("gauss", []), ("prob", []), ("prob", ["--temperature", "2"]), ("gauss-full", [])])
def test_fuse_equals_the_command_line_bit_for_bit(two_networks, tmp_path, method, extra):
    d, maps, means, variances, grid = two_networks
    subprocess.run([CLI, "fuse", "--method", method, "--pred", str(d / "p0.h5"), "--pred", str(d / "p1.h5"), "--out",
                    str(tmp_path / "f.h5"), *extra], check=True, capture_output=True)
    temperature = float(extra[1]) if extra else 1.0
    # Each rule is given what it reads: the others' inputs are refused (test below).
    given = dict(variances=variances) if method in ("avg", "gauss") else dict(maps=maps, grid=grid)
    got = csipos.fuse(method, means, temperature=temperature, **given)
    with h5py.File(tmp_path / "f.h5") as f:
        assert np.array_equal(got["positions"], f["positions_est"][:])
        assert np.array_equal(got["variance"], f["variance"][:])
        if method == "prob":
            assert np.array_equal(got["maps"], f["probmaps"][:])
            assert got["floored"] == 0


def test_bad_inputs_raise_with_the_reason(two_networks):
    _, maps, means, variances, grid = two_networks
    with pytest.raises(ValueError, match="needs variances"):
        csipos.fuse("gauss", means)
    with pytest.raises(ValueError, match=r"variances: must have shape \(40, 2, 2\)"):
        csipos.fuse("gauss", means, variances=variances[:, :1])
    with pytest.raises(ValueError, match="fuses the maps"):
        csipos.fuse("prob", means)
    with pytest.raises(TypeError, match="got dtype float64"):
        csipos.fuse("prob", means, maps=maps.astype(np.float64), grid=grid)
    with pytest.raises(ValueError, match=r"grid: must have shape \(36, 2\)"):
        csipos.fuse("prob", means, maps=maps, grid=grid[:5])
    with pytest.raises(ValueError, match="unknown"):
        csipos.fuse("median", means, variances=variances)
    with pytest.raises(ValueError, match="temperature"):
        csipos.fuse("prob", means, maps=maps, grid=grid, temperature=0)
    with pytest.raises(ValueError, match="method 'nn' needs weights"):
        csipos.fuse("nn", means, maps=maps, grid=grid)


def test_gauss_full_takes_covariances_or_computes_them_from_the_maps(two_networks):
    """Live reports carry each map's full covariance (Eq. covariancematrix); given them, gauss-full
    equals gauss-full on the maps themselves, and the diagonal alone serves avg and gauss."""
    _, maps, means, variances, grid = two_networks
    m = maps.astype(np.float64)
    centred = grid[None, None, :, :] - means[:, :, None, :]                      # [N, B, K, D]
    covariances = np.einsum("nbk,nbki,nbkj->nbij", m, centred, centred)       # [N, B, D, D]
    from_maps = csipos.fuse("gauss-full", means, maps=maps, grid=grid)
    given = csipos.fuse("gauss-full", means, covariances=covariances)
    with pytest.raises(ValueError, match="maps: method 'gauss-full' computes covariances from the maps when none are given; with covariances, leave"):
        csipos.fuse("gauss-full", means, covariances=covariances, maps=maps, grid=grid)
    np.testing.assert_allclose(given["positions"], from_maps["positions"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(given["covariance"], from_maps["covariance"], rtol=1e-9, atol=1e-15)
    assert np.array_equal(np.diagonal(given["covariance"], axis1=1, axis2=2), given["variance"])
    diagonal = np.ascontiguousarray(np.diagonal(covariances, axis1=2, axis2=3))
    for rule in ("avg", "gauss"):
        assert np.array_equal(csipos.fuse(rule, means, covariances=covariances)["positions"],
                              csipos.fuse(rule, means, variances=diagonal)["positions"])
    with pytest.raises(ValueError, match="needs covariances"):
        csipos.fuse("gauss-full", means)
    with pytest.raises(ValueError, match="not both"):
        csipos.fuse("gauss", means, variances=variances, covariances=covariances)


def test_estimates_no_network_produces_are_refused_and_unusable_rows_stay_nan():
    """As the service checks a report: negative variances, indefinite or asymmetric covariances,
    maps with NaN, negative entries or another sum raise; a row whose mean is NaN (Model.predict's
    unusable row) is no estimate and fuses to NaN."""
    grid = csipos.Grid.regular([0, 0], [1, 1], [3, 3]).points
    means = np.array([[[0.2, 0.2], [0.8, 0.8]]])
    ok_var = np.full((1, 2, 2), 0.1)
    bad_var = np.array([[[0.1, 0.1], [-0.05, -0.05]]])
    with pytest.raises(ValueError, match=r"variances\[0, 1, 0\]: -0.05; a variance is finite and >= 0"):
        csipos.fuse("gauss", means, variances=bad_var)
    eye = np.broadcast_to(np.eye(2) * 0.1, (1, 2, 2, 2)).copy()
    indefinite, asymmetric = eye.copy(), eye.copy()
    indefinite[0, 1] = -0.05 * np.eye(2)
    asymmetric[0, 1, 0, 1] = 0.05
    with pytest.raises(ValueError, match=r"covariances\[0, 1\]: not positive semi-definite"):
        csipos.fuse("gauss-full", means, covariances=indefinite)
    with pytest.raises(ValueError, match=r"covariances\[0, 1\]: not symmetric"):
        csipos.fuse("gauss-full", means, covariances=asymmetric)
    flat = np.full((1, 2, 9), 1 / 9, np.float32)
    for damage, reason in ((lambda m: m.__setitem__((0, 1), np.nan), r"maps\[0, 1, 0\]: nan; probabilities are finite and >= 0"),
                           (lambda m: m.__setitem__((0, 1, 0), -1.0), r"maps\[0, 1, 0\]: -1; probabilities"),
                           (lambda m: m.__setitem__((0, 1), 5.0), r"maps\[0, 1\]: sums to 45; a probability map sums to 1")):
        m = flat.copy()
        damage(m)
        with pytest.raises(ValueError, match=reason):
            csipos.fuse("prob", means, maps=m, grid=grid)
    # A variance computed as E[x^2] - E[x]^2 of a one-cell map is 0 to rounding, maybe just below.
    tiny = ok_var.copy()
    tiny[0, 1, 0] = -1e-17
    assert np.isfinite(csipos.fuse("gauss", means, variances=tiny)["positions"]).all()
    # ... and of sharp float32 maps as docs/python.md computes them, a float32 rounding below 0:
    # accepted as variances and as covariances alike, as the live service accepts such reports.
    room = csipos.Grid.regular([1.2, 1.0], [4.2, 5.5], [22, 22]).points
    rng = np.random.default_rng(1)
    logits = rng.normal(size=(400, 2, 484)) * 3
    logits[np.arange(400)[:, None], np.arange(2), rng.integers(484, size=(400, 2))] += rng.uniform(10, 40, size=(400, 2))
    e = np.exp(logits - logits.max(-1, keepdims=True))
    sharp = (e / e.sum(-1, keepdims=True)).astype(np.float32)
    mu = sharp.astype(np.float64) @ room
    var = sharp.astype(np.float64) @ room**2 - mu**2
    cov = np.einsum("nbk,kd,ke->nbde", sharp.astype(np.float64), room, room) - np.einsum("nbd,nbe->nbde", mu, mu)
    assert var.min() < 0
    assert np.isfinite(csipos.fuse("gauss", mu, variances=var)["positions"]).all()
    assert np.isfinite(csipos.fuse("gauss-full", mu, covariances=cov)["positions"]).all()
    below = var.copy()
    below[0, 0, 0] = -1e-3  # beyond float32 rounding at these coordinates
    with pytest.raises(ValueError, match=r"variances\[0, 0, 0\]: -0.001; a variance is finite and >= 0"):
        csipos.fuse("gauss", mu, variances=below)
    unusable = np.concatenate([means, [[[np.nan, np.nan], [0.8, 0.8]]]])
    got = csipos.fuse("gauss", unusable, variances=np.concatenate([ok_var, [[[np.nan, np.nan], [0.1, 0.1]]]]))["positions"]
    assert np.isfinite(got[0]).all() and np.isnan(got[1]).all()
    half = unusable.copy()
    half[1, 0, 1] = 0.5  # a mean NaN in one coordinate only is unusable as a whole
    half_var = np.concatenate([ok_var, ok_var])
    assert np.isnan(csipos.fuse("avg", half, variances=half_var)["positions"][1]).all()
    # prob reads only the maps: a row with an unusable network's is unusable fused too, as the
    # other rules and Locator give it, not the other networks' conflation alone.
    g = csipos.Grid.regular([0, 0], [1, 1], [3, 3]).points
    flat = np.full((2, 2, 9), 1 / 9, np.float32)
    flat[1, 0] = 0  # Model.predict's map of an unusable row
    fused = csipos.fuse("prob", unusable, maps=flat, grid=g)
    assert np.isfinite(fused["positions"][0]).all() and np.isnan(fused["positions"][1]).all() and np.isnan(fused["maps"][1]).all()
    with pytest.raises(ValueError, match=r"means\[0, 0\]: a coordinate beyond 1e\+07 m"):
        csipos.fuse("gauss", np.array([[[1e308, 3.0], [0.8, 0.8]]]), variances=ok_var)
    with pytest.raises(ValueError, match=r"variances\[0, 0, 0\]: 1e\+15 m\^2, beyond \(1e\+07 m\)\^2"):
        csipos.fuse("gauss", means, variances=np.full((1, 2, 2), 1e15))
    with pytest.raises(ValueError, match=r"covariances\[0, 0\]: a variance of 1e\+200 m\^2, beyond \(1e\+07 m\)\^2"):
        csipos.fuse("gauss-full", means, covariances=np.tile(np.eye(2) * 1e200, (1, 2, 1, 1)))
    with pytest.raises(ValueError, match=r"means\[0, 0\]: not finite"):
        csipos.fuse("gauss", np.array([[[np.inf, 0.2], [0.8, 0.8]]]), variances=ok_var)
    with pytest.raises(ValueError, match=r"positions\[0\]: nan is not a position"):
        csipos.targets(np.array([[np.nan, 0.5]]), csipos.Grid.regular([0, 0], [1, 1], [3, 3]))


def test_what_a_rule_does_not_read_is_refused(two_networks):
    _, maps, means, variances, grid = two_networks
    with pytest.raises(ValueError, match="variance_floor raises the variances Gaussian conflation divides by: it is for 'gauss' and 'gauss-full', not 'avg'"):
        csipos.fuse("avg", means, variances=variances, variance_floor=5.0)
    with pytest.raises(ValueError, match="not 'prob'"):
        csipos.fuse("prob", means, maps=maps, grid=grid, variance_floor=1e-6)
    with pytest.raises(ValueError, match="maps: method 'avg' fuses the means and variances, not the maps"):
        csipos.fuse("avg", means, variances=variances, maps=maps, grid=grid)
    with pytest.raises(ValueError, match="grid: is the maps' grid; method 'gauss' is given no maps"):
        csipos.fuse("gauss", means, variances=variances, grid=grid)
    with pytest.raises(ValueError, match="variances: method 'prob' does not read them"):
        csipos.fuse("prob", means, variances=variances, maps=maps, grid=grid)
    for bad in (np.inf, 0.0, np.nan):
        with pytest.raises(ValueError, match="variance_floor: must be finite and > 0"):
            csipos.fuse("gauss", means, variances=variances, variance_floor=bad)
    assert np.isfinite(csipos.fuse("gauss", means, variances=variances, variance_floor=1e-4)["positions"]).all()


def test_grids_and_maps_that_are_none_are_refused():
    """A grid over NaN positions or with a negative margin, a grid point that is NaN, moments of a
    map that is none, a covariance that is NaN (said so), temperature for a rule without it."""
    ok = np.array([[0.0, 0.0], [1.0, 1.0]])
    with pytest.raises(ValueError, match="position 0 is not finite"):
        csipos.Grid.over(np.array([[np.nan, 0.0], [1.0, 1.0]]), [3, 3])
    with pytest.raises(ValueError, match="grid margin = -0.6 m; must be finite and >= 0"):
        csipos.Grid.over(ok, [3, 3], margin=-0.6)
    g = csipos.Grid.regular([0, 0], [3, 3], [4, 4]).points.copy()
    g[0, 0] = np.nan
    maps = np.full((1, 2, 16), 1 / 16, np.float32)
    with pytest.raises(ValueError, match=r"grid\[0\]: nan is not a grid point"):
        csipos.fuse("prob", np.array([[[1.0, 1.0], [2.0, 2.0]]]), maps=maps, grid=g)
    small = csipos.Grid.regular([0, 0], [1, 1], [3, 3])
    with pytest.raises(ValueError, match=r"maps\[0, 0\]: -1; probabilities are finite and >= 0"):
        small.moments(np.array([[-1, 2, 0, 0, 0, 0, 0, 0, 0]], np.float32))
    with pytest.raises(ValueError, match=r"maps\[0, 0\]: nan"):
        small.moments(np.full((1, 9), np.nan, np.float32))
    cov = np.broadcast_to(np.eye(2) * 0.1, (1, 2, 2, 2)).copy()
    cov[0, 0, 0, 0] = np.nan
    with pytest.raises(ValueError, match=r"covariances\[0, 0\]: not finite"):
        csipos.fuse("gauss-full", np.array([[[0.2, 0.2], [0.8, 0.8]]]), covariances=cov)
    with pytest.raises(ValueError, match="temperature tempers probability conflation: it is for method 'prob', not 'gauss'"):
        csipos.fuse("gauss", np.array([[[0.2, 0.2], [0.8, 0.8]]]), variances=np.full((1, 2, 2), 0.1), temperature=3.0)
