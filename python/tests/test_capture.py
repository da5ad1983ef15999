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
    # A file of which no row is kept raises with the import's account, as `csipos import` exits 1.
    (tmp_path / "x.dat").write_bytes(b"\x00\x01")
    with pytest.raises(ValueError, match=r"x.dat': no rows kept \(read 0 packets, kept 0 rows; dropped: 1 truncated record"):
        csipos.import_intel5300(str(tmp_path / "x.dat"))
    (tmp_path / "empty.csi").write_bytes(b"")
    for read in (csipos.import_feitcsi, csipos.import_picoscenes, csipos.import_esp32):
        with pytest.raises(ValueError, match="no rows kept"):
            read(str(tmp_path / "empty.csi"))
    # The carrier a FeitCSI file does not record: assumed, and said.
    with pytest.warns(UserWarning, match="FeitCSI files do not record the carrier; 5180 MHz assumed"):
        with pytest.raises(ValueError, match="no rows kept"):
            csipos.import_feitcsi(str(tmp_path / "empty.csi"))
    with pytest.raises(ValueError, match="nexmon Q before I is the int16 order of 4339 and 43455c0 firmware; chip 4366c0"):
        csipos.import_nexmon(str(tmp_path / "missing.pcap"), q_before_i=True)
    with pytest.raises(ValueError, match="channel = 300"):
        csipos.import_intel5300(str(tmp_path / "x.dat"), channel=300)
    (tmp_path / "d").mkdir()
    with pytest.raises(ValueError, match="it is a directory, not a file"):
        csipos.import_feitcsi(str(tmp_path / "d"))
    with pytest.raises(ValueError, match="ltf"):
        csipos.import_esp32(str(tmp_path / "x.csv"), ltf="vht")


FIXTURES = os.environ.get("CSIPOS_FIXTURES_DIR", "")


@pytest.mark.parametrize("fmt, capture, options", [
    ("feitcsi", "feitcsi/HESU40_5500.csi", {"carrier_hz": 5.5e9}),
    ("picoscenes", "picoscenes/picoscenes_ax200_example.csi", {}),
    ("picoscenes", "picoscenes/picoscenes_ax200_example.csi", {"num_tones": 48}),
    ("picoscenes", "picoscenes/picoscenes_iwl5300_example.csi", {"num_rx": 2, "num_tx": 2}),
])
def test_ax200_importers_equal_the_command_line_bit_for_bit(tmp_path, fmt, capture, options):
    path = os.path.join(FIXTURES, capture)
    if not os.path.isfile(path):
        pytest.skip(f"the reference captures are not at '{FIXTURES}' (set CSIPOS_FIXTURES_DIR)")
    flags = []
    if "carrier_hz" in options:
        flags += ["--carrier-mhz", str(options["carrier_hz"] / 1e6)]
    if "num_tones" in options:
        flags += ["--select-tones", str(options["num_tones"])]
    if "num_rx" in options:
        flags += ["--select-antennas", f"{options['num_rx']}x{options['num_tx']}"]
    out = tmp_path / "ds.h5"
    subprocess.run([CLI, "import", fmt, "--capture", path, "--position", "1", "2", "--out", str(out)] + flags, check=True, capture_output=True)
    got = getattr(csipos, f"import_{fmt}")(path, **options)
    with h5py.File(out) as f:
        assert np.array_equal(got["csi"], f["ap/0/csi"][:])
        assert np.array_equal(got["time_s"], f["time_s"][:])
        assert got["used"] == f["subcarriers_used"][:].tolist() and got["carrier_hz"] == f.attrs["carrier_hz"]
    assert got["report"]["rows_kept"] == got["csi"].shape[0] > 0


def test_shape_selection_is_checked(tmp_path):
    with pytest.raises(ValueError, match="num_rx = 0"):
        csipos.import_picoscenes(str(tmp_path / "x.csi"), num_rx=0)
    with pytest.raises(ValueError, match="missing.csi"):
        csipos.import_feitcsi(str(tmp_path / "missing.csi"))
