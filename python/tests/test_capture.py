# SPDX-License-Identifier: MIT
"""csipos.import_nexmon against `csipos import nexmon` on a capture `csipos export-nexmon` wrote
(the same rows bit for bit), and the importers' errors."""
import os
import subprocess

import h5py
import numpy as np
import pytest

import csipos

CLI = os.environ["CSIPOS_CLI"]


def test_import_nexmon_equals_the_command_line_bit_for_bit(tmp_path):
    subprocess.run([CLI, "simulate", "--scenario", "lab-los", "--out", str(tmp_path), "--train", "5", "--test", "40"],
                   check=True, capture_output=True)
    subprocess.run([CLI, "export-nexmon", "--in", str(tmp_path / "test.h5"), "--out-dir", str(tmp_path / "frames")],
                   check=True, capture_output=True)
    pcap = tmp_path / "frames" / "AP1.pcap"
    subprocess.run([CLI, "import", "nexmon", "--capture", str(pcap), "--position", "1", "2", "--out", str(tmp_path / "imported.h5")],
                   check=True, capture_output=True)
    got = csipos.import_nexmon(str(pcap))
    with h5py.File(tmp_path / "imported.h5") as f:
        assert np.array_equal(got["csi"], f["ap/0/csi"][:])
        assert np.array_equal(got["time_s"], f["time_s"][:])
        assert got["used"] == f["subcarriers_used"][:].tolist() and got["carrier_hz"] == f.attrs["carrier_hz"]
    r = got["report"]
    assert r["rows_kept"] == 40 and got["csi"].shape == (40, 256, 4, 2) and "kept 40 rows" in r["summary"]


def test_importers_raise_with_the_file_and_reason(tmp_path):
    with pytest.raises(ValueError, match="missing.pcap"):
        csipos.import_nexmon(str(tmp_path / "missing.pcap"))
    with pytest.raises(ValueError, match="4366c1"):
        csipos.import_nexmon(str(tmp_path / "missing.pcap"), chip="4366c1")
    with pytest.raises(ValueError, match="missing.dat"):
        csipos.import_intel5300(str(tmp_path / "missing.dat"))
    (tmp_path / "x.dat").write_bytes(b"\x00\x01")  # a damaged log is read and its damage counted, as by the CLI
    r = csipos.import_intel5300(str(tmp_path / "x.dat"))["report"]
    assert r["rows_kept"] == 0 and r["dropped"] == {"truncated record at the end of the file": 1}
    with pytest.raises(ValueError, match="ltf"):
        csipos.import_esp32(str(tmp_path / "x.csv"), ltf="vht")
