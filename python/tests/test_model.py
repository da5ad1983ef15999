# SPDX-License-Identifier: MIT
"""csipos.Model and csipos.Locator (the Torch-free inference form) against `csipos predict` and
`csipos fuse` on the same rows, NN fusion from Python, their errors, and that they run without
LibTorch."""
import importlib.util
import os
import subprocess
import sys
import threading

import h5py
import numpy as np
import pytest

import csipos

CLI = os.environ["CSIPOS_CLI"]
pytestmark = pytest.mark.skipif(importlib.util.find_spec("csipos._model") is None,
                                reason="csipos._model is not built (-DCSIPOS_WITH_TORCH=OFF)")
# The inference form folds BatchNorm into the weights: equal to LibTorch's pass within float rounding.
TOL_M = 1e-5


def run(*args):
    return subprocess.run([CLI, *map(str, args)], check=True, capture_output=True, text=True)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """Two small probability-map networks (AP1 and AP2, TX 0) on a 2-AP room, their predictions
    on the test rows, and NN fusion's layer fitted on their training-row maps."""
    d = tmp_path_factory.mktemp("models")
    run("simulate", "--scenario", "livingroom-multipoint", "--out", d / "mp", "--train", "300", "--test", "40", "--seed", "5")
    small = ["--hidden", 64, 64, 32, 32, 32, "--epochs", 2, "--batch", 32, "--grid", 6, "--threads", 2, "--quiet"]
    for b in (0, 1):
        run("train", "--train", d / "mp/train.h5", "--out", d / f"ap{b}.ckpt", "--ap", b, "--tx", 0, "--calibration-fraction", 0.2, *small)
        run("predict", "--model", d / f"ap{b}.ckpt", "--in", d / "mp/test.h5", "--out", d / f"ap{b}.h5")
        run("predict", "--model", d / f"ap{b}.ckpt", "--in", d / "mp/train.h5", "--out", d / f"ap{b}-train.h5")
    run("train", "--train", d / "mp/train.h5", "--out", d / "coords.ckpt", "--ap", 0, "--output", "coords", *small)
    run("train", "--train", d / "mp/train.h5", "--out", d / "ap0-s2.ckpt", "--ap", 0, "--tx", 0, "--seed", 2, *small)
    run("fuse", "--method", "nn", "--pred", d / "ap0.h5", "--pred", d / "ap1.h5", "--fit-pred", d / "ap0-train.h5",
        "--fit-pred", d / "ap1-train.h5", "--fit-truth", d / "mp/train.h5", "--epochs", 3, "--save-weights", d / "nn.h5",
        "--out", d / "fused-nn.h5")
    return d


def test_predict_equals_csipos_predict(trained):
    ds = csipos.Dataset(str(trained / "mp/test.h5"))
    rows = ds.read()
    for b in (0, 1):
        m = csipos.Model.load(str(trained / f"ap{b}.ckpt"))
        assert m.output == "probmap" and m.spec["ap"] == f"AP{b + 1}" and m.spec["tx"] == 0 and m.report["epochs"] == 2
        got = m.predict(rows, ds.header)
        with h5py.File(trained / f"ap{b}.h5") as f:
            src = f["source_row"][:]
            assert got["usable"].sum() == len(src)
            assert np.abs(got["positions"][src] - f["positions_est"][:]).max() < TOL_M
            assert np.abs(got["variance"][src] - f["variance"][:]).max() < TOL_M
            assert np.abs(got["maps"][src] - f["probmaps"][:]).max() < 1e-6
            assert np.array_equal(m.grid.points, f["grid_points"][:])
        assert m.grid.shape == [6, 6]
        # Its covariance calibrated on 60 of the 300 training rows, the last 3 of each of 20 stretches: the raw variance is
        # the map's own, the stated one that times the scale, on CSI and on features alike.
        c = m.calibration
        assert c["num_rows"] == 60 and c["rows"][-1] == 300 and len(c["rows"]) == 40 and c["variance_scale"] > 0 and len(c["level_scales"]) == 3
        raw = m.predict(rows, ds.header, covariance="raw")
        assert np.allclose(got["variance"][src], c["variance_scale"] * raw["variance"][src], rtol=1e-12)
        assert np.array_equal(got["positions"], raw["positions"], equal_nan=True)
        # The same network on its own features (csipos.features of its AP and TX antenna).
        spec = m.spec["features"]
        x, ok = csipos.features(rows["csi"][b], spec["type"], compact=spec["compact"], per_tx=True, used=ds.header["used"],
                                carrier_hz=ds.header["carrier_hz"])
        on_features = m.predict(features=np.ascontiguousarray(x[:, 0]))
        assert np.abs(on_features["positions"][ok] - got["positions"][ok]).max() < 1e-9
        assert np.abs(on_features["variance"][ok] - got["variance"][ok]).max() < 1e-9
        raw_features = m.predict(features=np.ascontiguousarray(x[:, 0]), covariance="raw")
        assert np.abs(raw_features["variance"][ok] - raw["variance"][ok]).max() < 1e-9
        with pytest.raises(ValueError, match="unknown covariance 'wide'"):
            m.predict(features=np.ascontiguousarray(x[:, 0]), covariance="wide")
        # Half-precision weights: the same estimates to within a few millimetres.
        half = m.predict(rows, ds.header, precision="f16", threads=2)
        assert np.nanmax(np.abs(half["positions"] - got["positions"])) < 5e-3
        # Packet by packet (the locator kept between calls), the same as the batch to rounding, and after
        # the f16 call in between the f32 weights again.
        for i in (0, 9, 39):
            one = m.predict({"csi": [c[i:i + 1] for c in rows["csi"]]}, ds.header)
            assert np.abs(one["positions"][0] - got["positions"][i]).max() < 1e-6, i  # batch 1 runs gemv, a batch sgemm
        # Rows flagged unheard at this network's AP are not usable.
        heard = np.ones(40, bool)
        heard[5] = False
        flagged = m.predict(dict(rows, valid=[heard, heard]), ds.header)
        assert not flagged["usable"][5] and np.isnan(flagged["positions"][5]).all() and flagged["usable"].sum() == got["usable"].sum() - 1


def test_a_coordinate_network(trained):
    m = csipos.Model.load(str(trained / "coords.ckpt"))
    ds = csipos.Dataset(str(trained / "mp/test.h5"))
    got = m.predict(ds.read(), ds.header)
    assert m.output == "coords" and m.grid is None and "maps" not in got
    assert got["positions"].shape == (40, 2) and not np.any(got["variance"][got["usable"]])


def test_locator_equals_csipos_fuse(trained, tmp_path):
    ds = csipos.Dataset(str(trained / "mp/test.h5"))
    rows = ds.read()
    models = [csipos.Model.load(str(trained / f"ap{b}.ckpt")) for b in (0, 1)]
    for method in ("prob", "gauss", "avg", "nn"):
        out = tmp_path / f"{method}.h5"
        if method == "nn":
            loc = csipos.Locator(models, ds.header, method="nn", nn_weights=str(trained / "nn.h5"))
            out = trained / "fused-nn.h5"
        else:
            loc = csipos.Locator(models, ds.header, method=method)
            run("fuse", "--method", method, "--pred", trained / "ap0.h5", "--pred", trained / "ap1.h5", "--out", out)
        got = loc.locate(rows)
        assert loc.num_networks == 2
        with h5py.File(out) as f:
            src = f["source_row"][:]
            assert np.abs(got["positions"][src] - f["positions_est"][:]).max() < TOL_M, method
            if method == "nn":  # the spread of NN fusion's fixes: its layer's held-out error, as fuse writes it
                with h5py.File(trained / "nn.h5") as w:
                    residual = np.diag(w["residual_covariance"][:])
                assert (residual > 0).all() and np.array_equal(got["variance"], np.tile(residual, (len(got["variance"]), 1)))
                assert np.array_equal(f["variance"][:], got["variance"][src])


def test_locator_honours_valid_flags_and_takes_turns_across_threads(trained):
    """Rows an AP did not hear (rows["valid"]) give NaN, the others the same positions; two
    threads calling one Locator get what one thread gets."""
    ds = csipos.Dataset(str(trained / "mp/test.h5"))
    rows = ds.read()
    loc = csipos.Locator([csipos.Model.load(str(trained / f"ap{b}.ckpt")) for b in (0, 1)], ds.header, method="prob")
    everything = loc.locate(rows)["positions"]
    heard = np.ones(len(rows["positions"]), bool)
    heard[[3, 17]] = False
    got = loc.locate(dict(rows, valid=[np.ones_like(heard), heard]))["positions"]
    assert np.isnan(got[[3, 17]]).all() and np.array_equal(np.delete(got, [3, 17], 0), np.delete(everything, [3, 17], 0))
    results = [None] * 4
    def run(k):
        results[k] = loc.locate(rows)["positions"]
    threads = [threading.Thread(target=run, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert all(np.array_equal(r, everything) for r in results)


def test_fuse_nn_from_python_equals_csipos_fuse(trained):
    maps, means = [], []
    for b in (0, 1):
        with h5py.File(trained / f"ap{b}.h5") as f:
            maps.append(f["probmaps"][:]), means.append(f["positions_est"][:])
    got = csipos.fuse("nn", np.stack(means, 1), maps=np.ascontiguousarray(np.stack(maps, 1)), weights=str(trained / "nn.h5"))
    with h5py.File(trained / "fused-nn.h5") as f:
        assert np.array_equal(got["positions"], f["positions_est"][:])
        assert np.array_equal(got["variance"], f["variance"][:])  # the layer's error, not a false 0
    with h5py.File(trained / "nn.h5") as w:
        assert np.array_equal(got["covariance"][0], w["residual_covariance"][:]) and np.diag(w["residual_covariance"][:]).min() > 0
    with pytest.raises(ValueError, match="method 'nn' needs weights"):
        csipos.fuse("nn", np.stack(means, 1), maps=np.ascontiguousarray(np.stack(maps, 1)))
    with pytest.raises(ValueError, match="fuses 2 maps per sample, got B = 1"):
        csipos.fuse("nn", means[0][:, None], maps=np.ascontiguousarray(maps[0][:, None]), weights=str(trained / "nn.h5"))
    with pytest.raises(ValueError, match="takes maps of 36 grid points, got K = 35"):
        csipos.fuse("nn", np.stack(means, 1), maps=np.ascontiguousarray(np.stack(maps, 1)[:, :, :35]), weights=str(trained / "nn.h5"))


def test_errors_name_what_is_wrong(trained):
    ds = csipos.Dataset(str(trained / "mp/test.h5"))
    m0, m1 = (csipos.Model.load(str(trained / f"ap{b}.ckpt")) for b in (0, 1))
    with pytest.raises(ValueError, match="not a csipos checkpoint"):
        csipos.Model.load(str(trained / "mp/test.h5"))
    with pytest.raises(ValueError, match=r"features: must have shape \(N, 1024\)"):
        m0.predict(features=np.zeros((3, 7), np.float32))
    with pytest.raises(TypeError, match="float32"):
        m0.predict(features=np.zeros((3, 1024)))
    with pytest.raises(ValueError, match="give rows"):
        m0.predict()
    with pytest.raises(ValueError, match="give the networks in the layer's order"):
        csipos.Locator([m1, m0], ds.header, method="nn", nn_weights=str(trained / "nn.h5"))
    with pytest.raises(ValueError, match="needs nn_weights"):
        csipos.Locator([m0, m1], ds.header, method="nn")
    seed2 = csipos.Model.load(str(trained / "ap0-s2.ckpt"))
    for method in ("gauss", "prob", "gauss-full"):  # seeds of one receiver: its evidence twice
        with pytest.raises(ValueError, match=r"models 0 \('.*ap0.ckpt'\) and 1 \('.*ap0-s2.ckpt'\) are both networks of AP 'AP1', TX 0: "):
            csipos.Locator([m0, seed2], ds.header, method=method)
    assert csipos.Locator([m0, seed2], ds.header, method="avg").num_networks == 2  # an average counts nothing twice
    one_ap = dict(ds.header, aps=ds.header["aps"][:1])
    with pytest.raises(ValueError, match=r"AP 'AP2' does not exist: 'the Locator's header' has APs 'AP1' \(or their indices 0..0\)"):
        csipos.Locator([m0, m1], one_ap)
    with pytest.raises(ValueError, match=r"model grid is 2-D; 'the Locator's header' has 3-D positions"):
        csipos.Locator([m0, m1], dict(ds.header, num_dims=3))


def test_python_is_as_strict_as_the_command_line(trained):
    """Another room is refused as by csipos predict (unless allow_mismatch), a row of non-finite
    features is never usable, and paths may be os.PathLike."""
    import pathlib
    ds = csipos.Dataset(pathlib.Path(trained / "mp/test.h5"))
    m0, m1 = (csipos.Model.load(pathlib.Path(trained / f"ap{b}.ckpt")) for b in (0, 1))
    rows = ds.read()
    other = dict(ds.header, scenario="kitchen-nlos")
    with pytest.raises(ValueError, match="model was trained on scenario 'livingroom-multipoint', 'the rows' header' is scenario 'kitchen-nlos'"):
        m0.predict(rows, other)
    assert m0.predict(rows, other, allow_mismatch=True)["usable"].any()
    moved = dict(ds.header, area_min_m=[0.0, 0.0])
    with pytest.raises(ValueError, match="another room or another frame"):
        csipos.Locator([m0, m1], moved)
    csipos.Locator([m0, m1], moved, allow_mismatch=True)
    x = np.ones((3, m0.num_features), np.float32)
    x[1, 5] = np.nan
    x[2, 0] = np.inf
    got = m0.predict(features=x)
    assert got["usable"].tolist() == [True, False, False] and np.isnan(got["positions"][1:]).all()
    huge = m0.predict(features=np.full((1, m0.num_features), 3e38, np.float32))  # finite, but the outputs overflow
    assert huge["usable"].tolist() == [False] and np.isnan(huge["positions"]).all()
    n = 4
    header = {"aps": [{"name": "AP1", "num_rx": 1, "num_tx": 1}], "bandwidth_hz": 20e6}
    rows = {"csi": [np.ones((n, 64, 1, 1), np.complex64)], "positions": np.zeros((n, 2)), "time_s": np.array([0.0, 1.0, np.nan, 3.0])}
    with pytest.raises(ValueError, match="time of row 2 is not finite"):
        csipos.write_dataset(pathlib.Path(trained / "nan-time.h5"), header, rows)
    assert not (trained / "nan-time.h5").exists()


def test_the_ofdm_grid_is_checked_and_headers_compare_by_value(trained):
    """Rows of another tone set are refused as by csipos predict (allow_mismatch does not lift it:
    the features would be of other tones); a header holding NumPy arrays or lists is the same
    header, call after call; one network twice in a Locator is refused; valid flags are flags."""
    import copy
    ds = csipos.Dataset(trained / "mp/test.h5")
    m0, m1 = (csipos.Model.load(trained / f"ap{b}.ckpt") for b in (0, 1))
    rows = ds.read()
    fewer = copy.deepcopy(ds.header)
    fewer["used"] = list(ds.header["used"][:100])
    for allow in (False, True):
        with pytest.raises(ValueError, match=r"model was trained on W = 256 with 242 trained tones; 'the rows' header' has W = 256 with 100"):
            m0.predict(rows, fewer, allow_mismatch=allow)
    with pytest.raises(ValueError, match="with 100"):
        csipos.Locator([m0, m1], fewer)
    first = m0.predict(rows, ds.header)["positions"]
    for form in (np.array, list, np.array):
        h = copy.deepcopy(ds.header)
        h["used"] = form(ds.header["used"])
        h["aps"][0]["position_m"] = form(ds.header["aps"][0]["position_m"])
        assert np.array_equal(m0.predict(rows, h)["positions"], first)
    with pytest.raises(ValueError, match="models 0 and 1 are the same network"):
        csipos.Locator([m0, csipos.Model.load(trained / "ap0.ckpt")], ds.header)
    flags = dict(rows, valid=[np.full(len(rows["positions"]), 0.5), np.ones(len(rows["positions"]), bool)])
    with pytest.raises(ValueError, match=r"rows\['valid'\]\[0\]: must be bool \(or 0/1 integers\), got dtype float64"):
        csipos.Locator([m0, m1], ds.header).locate(flags)
    flags["valid"][0] = np.full(len(rows["positions"]), 2)
    with pytest.raises(ValueError, match=r"rows\['valid'\]\[0\]\[0\] = 2; must be 0 or 1"):
        csipos.Locator([m0, m1], ds.header).locate(flags)


def test_models_run_without_libtorch(trained):
    """Model and Locator read the checkpoints' inference form: no LibTorch in the process, before
    or after a model is loaded and run."""
    code = ("import csipos, sys\n"
            "csipos.features, csipos.Dataset\n"
            "assert 'csipos._model' not in sys.modules\n"
            "m = csipos.Model.load(sys.argv[1])\n"
            "ds = csipos.Dataset(sys.argv[2])\n"
            "p = m.predict(ds.read(0, 4), ds.header)\n"
            "assert p['positions'].shape == (4, 2)\n"
            "maps = open('/proc/self/maps').read()\n"
            "assert 'libtorch' not in maps and 'libc10' not in maps, 'LibTorch loaded'\n")
    subprocess.run([sys.executable, "-c", code, str(trained / "ap0.ckpt"), str(trained / "mp/test.h5")], check=True, env=os.environ)
