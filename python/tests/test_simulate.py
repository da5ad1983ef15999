# SPDX-License-Identifier: MIT
"""csipos.simulate against `csipos simulate` (the same rows bit for bit) and its errors."""
import json
import os
import subprocess

import h5py
import numpy as np
import pytest

import csipos

CLI = os.environ["CSIPOS_CLI"]


@pytest.mark.parametrize("scenario,threads", [("lab-los", 1), ("livingroom-multipoint", 2)])
def test_simulate_equals_the_command_line_bit_for_bit(tmp_path, scenario, threads):
    subprocess.run([CLI, "simulate", "--scenario", scenario, "--out", str(tmp_path), "--train", "40", "--test", "15", "--seed", "3"],
                   check=True, capture_output=True)
    got = csipos.simulate(scenario, train=40, test=15, seed=3, threads=threads)
    h = got["header"]
    for split in ("train", "test"):
        with h5py.File(tmp_path / f"{split}.h5") as f:
            rows = got[split]
            assert len(rows["csi"]) == len(f["ap"]) == len(h["aps"])
            for b, csi in enumerate(rows["csi"]):
                assert csi.dtype == np.complex64 and csi.flags.c_contiguous
                assert np.array_equal(csi, f[f"ap/{b}/csi"][:]), f"{split} AP {b}"
                assert h["aps"][b]["name"] == f[f"ap/{b}"].attrs["name"]
            assert np.array_equal(rows["positions"], f["positions"][:])
            assert np.array_equal(rows["time_s"], f["time_s"][:])
            assert h["used"] == f["subcarriers_used"][:].tolist() and h["carrier_hz"] == f.attrs["carrier_hz"]


def test_a_scenario_as_json_and_bad_requests(tmp_path):
    config = json.loads(subprocess.run([CLI, "simulate", "--scenario", "lab-los", "--dump-config"], check=True,
                                       capture_output=True, text=True).stdout)
    config["aps"][0]["name"] = "NorthWall"
    got = csipos.simulate(config=json.dumps(config), train=5, test=5)
    assert got["header"]["aps"][0]["name"] == "NorthWall" and got["train"]["csi"][0].shape == (5, 256, 4, 2)
    with pytest.raises(ValueError, match="unknown scenario|no preset|unknown"):
        csipos.simulate("moon-base", train=5, test=5)
    with pytest.raises(ValueError, match=r"^train = 0; must be >= 1$"):
        csipos.simulate(train=0, test=5)
    with pytest.raises(ValueError, match="config"):
        csipos.simulate(config="{not json", train=5, test=5)
    # Counts and seeds are whole numbers, named when they are not (not pybind11's "incompatible
    # function arguments", which names none).
    with pytest.raises(ValueError, match=r"^train = -1; must be >= 1$"):
        csipos.simulate(train=-1, test=5)
    with pytest.raises(ValueError, match=r"^seed = -1; must be in \[0, 2\^64 - 1\]$"):
        csipos.simulate(train=5, test=5, seed=-1)
    # Every seed of the CLI's --seed, so a campaign of any seed is reproduced in Python.
    big = csipos.simulate(train=2, test=1, seed=2**64 - 1)
    subprocess.run([CLI, "simulate", "--scenario", "lab-los", "--train", "2", "--test", "1", "--seed", str(2**64 - 1),
                          "--out", str(tmp_path / "big")], check=True, capture_output=True)
    with h5py.File(tmp_path / "big" / "train.h5") as f:
        assert np.array_equal(f["positions"][()], big["train"]["positions"])
    with pytest.raises(TypeError, match=r"^train: must be a whole number, got 2.5 \(float\)$"):
        csipos.simulate(train=2.5, test=5)
    with pytest.raises(TypeError, match=r"^test: must be a whole number, got True \(bool\)$"):
        csipos.simulate(train=5, test=True)
    with pytest.raises(ValueError, match=r"^threads = 100000; must be in \[1, "):
        csipos.simulate(train=5, test=5, threads=100000)
    assert csipos.simulate(train=np.int64(3), test=np.uint8(2))["train"]["csi"][0].shape[0] == 3
    with pytest.raises(ValueError, match=r"simulate: 1000000000000 \+ 5 rows need .* GB in memory, and this machine has .* GB"):
        csipos.simulate("lab-los", train=10**12, test=5)
    slow = json.loads(json.dumps(config))
    slow["train_trajectory"]["packet_rate_hz"] = 1e-7
    with pytest.raises(ValueError, match=r"packet_rate_hz = 1e-07; must be in \[0.01, 1e5\]"):
        csipos.simulate(config=json.dumps(slow), train=20, test=5)
    twins = json.loads(json.dumps(config))
    twins["aps"].append(dict(twins["aps"][0], name="NorthWall"))
    with pytest.raises(ValueError, match="are both named 'NorthWall'"):
        csipos.simulate(config=json.dumps(twins), train=5, test=5)
    with pytest.raises(ValueError, match=r"give scenario \('kitchen-nlos'\) or config, not both"):
        csipos.simulate("kitchen-nlos", config=json.dumps(config), train=5, test=5)
