# SPDX-License-Identifier: MIT
"""csipos.Dataset and csipos.write_dataset against the command line's files (the same values, the
same file) and their errors; csipos.simulate(out=) against `csipos simulate`."""
import os
import stat
import subprocess

import h5py
import numpy as np
import pytest

import csipos

CLI = os.environ["CSIPOS_CLI"]


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    d = tmp_path_factory.mktemp("campaign")
    subprocess.run([CLI, "simulate", "--scenario", "livingroom-multipoint", "--out", str(d), "--train", "30", "--test", "10", "--seed", "4"],
                   check=True, capture_output=True)
    return d


def same_file_contents(a, b, skip_attrs=("created_by",)):
    """Every dataset and attribute of two HDF5 files equal (attributes in skip_attrs aside)."""
    with h5py.File(a) as fa, h5py.File(b) as fb:
        names_a, names_b = [], []
        fa.visit(names_a.append), fb.visit(names_b.append)
        assert sorted(names_a) == sorted(names_b)
        for name in names_a:
            oa, ob = fa[name], fb[name]
            assert sorted(oa.attrs) == sorted(ob.attrs), name
            for k in oa.attrs:
                if k not in skip_attrs:
                    assert np.array_equal(oa.attrs[k], ob.attrs[k]), f"{name} attribute {k}"
            if isinstance(oa, h5py.Dataset):
                assert oa.dtype == ob.dtype and np.array_equal(oa[()], ob[()]), name
        for k in fa.attrs:
            if k not in skip_attrs:
                assert np.array_equal(fa.attrs[k], fb.attrs[k]), f"attribute {k}"


def test_read_equals_h5py_and_chunks_cover_the_rows(campaign):
    path = campaign / "train.h5"
    ds = csipos.Dataset(str(path))
    assert len(ds) == 30 and "30 rows, 2 APs" in repr(ds)
    rows = ds.read()
    with h5py.File(path) as f:
        for b in range(2):
            assert rows["csi"][b].dtype == np.complex64 and rows["csi"][b].flags.owndata is False  # the reader's own buffer
            assert np.array_equal(rows["csi"][b], f[f"ap/{b}/csi"][:])
            assert ds.header["aps"][b]["name"] == f[f"ap/{b}"].attrs["name"]
        assert np.array_equal(rows["positions"], f["positions"][:]) and np.array_equal(ds.positions(), f["positions"][:])
        assert np.array_equal(rows["time_s"], f["time_s"][:])
        assert ds.header["used"] == f["subcarriers_used"][:].tolist() and ds.header["carrier_hz"] == f.attrs["carrier_hz"]
    part = ds.read(7, 5)
    assert np.array_equal(part["csi"][1], rows["csi"][1][7:12]) and np.array_equal(part["positions"], rows["positions"][7:12])
    assert len(ds.read(25, 100)["positions"]) == 5  # clipped to the end
    firsts, chunks = zip(*ds.chunks(8))
    assert firsts == (0, 8, 16, 24)
    assert np.array_equal(np.concatenate([c["csi"][0] for c in chunks]), rows["csi"][0])
    with pytest.raises(IndexError, match="first = 31: the dataset has 30 rows"):
        ds.read(31)
    with pytest.raises(IndexError, match=r"first = -1: the dataset has 30 rows \(counted from 0; no negative index\)"):
        ds.read(-1)
    with pytest.raises(ValueError, match="count = -2; must be >= 0"):
        ds.read(0, -2)
    ds.close()
    with pytest.raises(ValueError, match="closed"):
        ds.read()
    with csipos.Dataset(str(path)) as again:
        assert len(again) == 30


def rewrite_csi(src, dst, userblock_size=0, **csi_layout):
    """src with every AP's CSI stored again with h5py's `csi_layout` (create_dataset's keywords)."""
    with h5py.File(src) as fs, h5py.File(dst, "w", userblock_size=userblock_size) as fd:
        for k, v in fs.attrs.items():
            fd.attrs[k] = v
        for name in fs:
            if name != "ap":
                fs.copy(name, fd)
        for b in fs["ap"]:
            g = fd.create_group(f"ap/{b}")
            for k, v in fs[f"ap/{b}"].attrs.items():
                g.attrs[k] = v
            for name in fs[f"ap/{b}"]:
                if name != "csi":
                    fs.copy(f"ap/{b}/{name}", g)
            csi = fs[f"ap/{b}/csi"][()]
            layout = dict(csi_layout)
            rows = layout.pop("rows", len(csi))  # written rows; the rest never allocated
            d = g.create_dataset("csi", shape=csi.shape, dtype=layout.pop("dtype", csi.dtype), **layout)
            d[:rows] = csi[:rows]


# csipos copies the CSI of raw rows itself (whole-row chunks or contiguous) and leaves the rest to
# HDF5: every layout h5py writes reads back as h5py reads it.
@pytest.mark.parametrize("layout", [
    {},                                                  # contiguous, h5py's default
    {"chunks": (7, 256, 4, 2)},                          # whole rows, 7 a chunk
    {"chunks": (4, 64, 2, 1)},                           # chunks of parts of rows
    {"chunks": (5, 256, 4, 2), "compression": "gzip"},   # filtered
    {"chunks": (8, 256, 4, 2), "rows": 12},              # chunks past row 16 never written
    {"dtype": ">c8"},                                    # big-endian floats
    {"userblock_size": 512},                             # HDF5's addresses start after 512 bytes
], ids=["contiguous", "whole-row-chunks", "part-row-chunks", "gzip", "unwritten-chunks", "big-endian", "user-block"])
def test_every_csi_layout_reads_as_h5py_reads_it(campaign, tmp_path, layout):
    path = tmp_path / "d.h5"
    rewrite_csi(campaign / "train.h5", path, **layout)
    ds = csipos.Dataset(str(path))
    with h5py.File(path) as f:
        for first, count in [(0, 30), (3, 11), (13, 9)]:
            rows = ds.read(first, count)
            for b in range(2):
                assert np.array_equal(rows["csi"][b], f[f"ap/{b}/csi"][first:first + count]), (layout, first, b)


def test_features_of_a_contiguous_csi_file_equal_the_chunked_files(campaign, tmp_path):
    rewrite_csi(campaign / "train.h5", tmp_path / "d.h5")
    for name, src in [("a.h5", campaign / "train.h5"), ("b.h5", tmp_path / "d.h5")]:
        subprocess.run([CLI, "features", "--in", str(src), "--out", str(tmp_path / name), "--ap", "1"], check=True, capture_output=True)
    with h5py.File(tmp_path / "a.h5") as fa, h5py.File(tmp_path / "b.h5") as fb:
        assert np.array_equal(fa["features"][()], fb["features"][()]) and np.array_equal(fa["source_row"][()], fb["source_row"][()])


def test_write_dataset_gives_the_command_line_file(campaign, tmp_path):
    """Rows read and written back make the same file csipos simulate wrote, value for value;
    the command line reads it as its own (features equal)."""
    src = campaign / "test.h5"
    ds = csipos.Dataset(str(src))
    out = tmp_path / "copy.h5"
    assert csipos.write_dataset(str(out), ds.header, ds.read(), chunk_rows=3) == 10
    same_file_contents(src, out)
    for f, name in ((src, "a"), (out, "b")):
        subprocess.run([CLI, "features", "--in", str(f), "--out", str(tmp_path / f"{name}.h5"), "--ap", "1"], check=True, capture_output=True)
    with h5py.File(tmp_path / "a.h5") as a, h5py.File(tmp_path / "b.h5") as b:
        assert np.array_equal(a["features"][:], b["features"][:])


def test_write_a_capture_with_valid_flags_and_a_minimal_header(tmp_path):
    """An importer's arrays as a dataset: the header needs only the APs and the bandwidth."""
    rng = np.random.default_rng(1)
    csi = (rng.standard_normal((6, 64, 2, 1)) + 1j * rng.standard_normal((6, 64, 2, 1))).astype(np.complex64)
    header = {"aps": [{"name": "kitchen", "num_rx": 2, "num_tx": 1}, {"name": "hall", "num_rx": 2, "num_tx": 1}], "bandwidth_hz": 20e6}
    valid = [np.array([1, 1, 0, 1, 1, 1], bool), np.ones(6, bool)]
    rows = {"csi": [csi, csi.copy()], "positions": rng.uniform(0, 3, (6, 2)), "valid": valid, "time_s": np.arange(6) * 0.1}
    csipos.write_dataset(str(tmp_path / "cap.h5"), header, rows)
    back = csipos.Dataset(str(tmp_path / "cap.h5"))
    assert back.header["num_subcarriers"] == 64 and back.header["cp_length"] == 16 and len(back.header["used"]) == 56
    assert "write_dataset" in back.header["created_by"]
    got = back.read()
    used = back.header["used"]
    assert np.array_equal(got["csi"][0][:, used], csi[:, used])  # trained tones as given,
    assert not np.any(np.delete(got["csi"][0], used, axis=1))      # the others stored as 0
    assert got["valid"][0].dtype == bool and np.array_equal(got["valid"][0], valid[0])
    assert np.array_equal(got["time_s"], rows["time_s"])
    inspect = subprocess.run([CLI, "inspect", str(tmp_path / "cap.h5")], check=True, capture_output=True, text=True).stdout
    assert "W = 64" in inspect
    # A header read from another file does not carry that file's writer into this one.
    csipos.write_dataset(str(tmp_path / "again.h5"), back.header | {"created_by": "csipos simulate"}, got)
    assert csipos.Dataset(str(tmp_path / "again.h5")).header["created_by"] == "csipos (Python) write_dataset"
    csipos.write_dataset(str(tmp_path / "again.h5"), back.header, got, created_by="my converter 1.2")
    assert csipos.Dataset(str(tmp_path / "again.h5")).header["created_by"] == "my converter 1.2"
    # No rows: nothing to state a power or an SNR of (not "-inf dB" and "nan dB").
    empty = {"csi": [csi[:0], csi[:0]], "positions": rows["positions"][:0]}
    csipos.write_dataset(str(tmp_path / "empty.h5"), header, empty)
    inspect = subprocess.run([CLI, "inspect", str(tmp_path / "empty.h5")], check=True, capture_output=True, text=True).stdout
    assert "heard 0 of 0" in inspect and "inf" not in inspect and "nan" not in inspect, inspect


def test_write_dataset_replaces_only_a_dataset(tmp_path):
    """A path naming someone's other file (a checkpoint, notes, a pcap) is refused, the file kept."""
    header = {"aps": [{"name": "AP1", "num_rx": 1, "num_tx": 1}], "bandwidth_hz": 20e6}
    rows = {"csi": [np.ones((2, 64, 1, 1), np.complex64)], "positions": np.zeros((2, 2))}
    (tmp_path / "notes.txt").write_text("survey notes\n")
    with pytest.raises(ValueError, match="notes.txt' exists and is not an HDF5 file, so not a csipos dataset: name another output file"):
        csipos.write_dataset(str(tmp_path / "notes.txt"), header, rows)
    assert (tmp_path / "notes.txt").read_text() == "survey notes\n"
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f["x"] = [1]
    with pytest.raises(ValueError, match="other.h5' exists and is an HDF5 file csipos did not write, not a csipos dataset"):
        csipos.write_dataset(str(tmp_path / "other.h5"), header, rows)
    csipos.write_dataset(str(tmp_path / "d.h5"), header, rows)
    assert csipos.write_dataset(str(tmp_path / "d.h5"), header, rows) == 2  # a dataset: replaced


def test_bad_headers_rows_and_files_raise_and_write_nothing(campaign, tmp_path):
    ds = csipos.Dataset(str(campaign / "test.h5"))
    rows, header = ds.read(), ds.header
    out = tmp_path / "bad.h5"
    cases = [
        (dict(header, colour="red"), rows, ValueError, "header: unknown key 'colour'"),
        ({k: v for k, v in header.items() if k != "aps"}, rows, ValueError, "header: missing 'aps'"),
        (dict(header, aps=[dict(header["aps"][0], num_rx="4"), header["aps"][1]]), rows, ValueError,
         r"header\['aps'\]\[0\]\['num_rx'\]: must be an integer, got str"),
        (header, dict(rows, csi=rows["csi"][:1]), ValueError, "rows\\['csi'\\]: one array per AP: the header has 2 APs, the rows 1"),
        (header, dict(rows, csi=[rows["csi"][0].tolist(), rows["csi"][1]]), TypeError, r"rows\['csi'\]\[0\]: must be a C-contiguous complex64 array .*, got list"),
        (header, dict(rows, csi=[rows["csi"][0].astype(np.complex128), rows["csi"][1]]), TypeError, "must be a C-contiguous complex64 array"),
        (header, dict(rows, csi=[rows["csi"][0][:, :, :2], rows["csi"][1]]), TypeError, "not contiguous"),
        (header, dict(rows, positions=rows["positions"][:5]), ValueError, r"rows\['positions'\]: must have shape \(10, 2\)"),
        (dict(header, bandwidth_hz=30e6), rows, ValueError, "30"),
        # A bandwidth (or spacing) the tone grid does not span describes another grid.
        (dict(header, bandwidth_hz=40e6), rows, ValueError, r"bandwidth_hz = 4e\+07; W = 256 tones 312.5 kHz apart span 80 MHz"),
        (dict(header, subcarrier_spacing_hz=78125.0), rows, ValueError, r"W = 256 tones 78.125 kHz apart span 20 MHz"),
        (dict(header, aps=[dict(header["aps"][0], name="a/b"), header["aps"][1]]), rows, ValueError,
         r"aps\[0\].name = 'a/b'; must be 1..64 printable characters without '/'"),
        (header, dict(rows, positions=np.where(np.arange(20).reshape(10, 2) == 3, 1e300, rows["positions"])), ValueError,
         "position of row 1 has a coordinate of 1e\\+300 m; beyond 1e\\+07 m it is no place on a floor plan"),
        (dict(header, aps=[dict(header["aps"][0], position_m=[np.nan, 0.0, 0.0]), header["aps"][1]]), rows, ValueError,
         r"aps\[0\].position_m = \[nan, 0, 0\]; coordinates are finite and within 1e\+07 m"),
    ]
    for h, r, error, message in cases:
        with pytest.raises(error, match=message):
            csipos.write_dataset(str(out), h, r)
    bad = dict(rows, positions=np.where(np.arange(20).reshape(10, 2) == 13, np.nan, rows["positions"]))
    with pytest.raises(ValueError, match="finite|NaN"):
        csipos.write_dataset(str(out), header, bad, chunk_rows=4)  # fails in the second chunk
    assert list(tmp_path.iterdir()) == [], "a failed write left a file"
    with pytest.raises(ValueError, match="cannot read"):
        csipos.Dataset(str(tmp_path / "missing.h5"))


def test_write_dataset_replaces_no_link_device_pipe_or_directory(campaign, tmp_path):
    """As the command line's outputs: the write would rename a file over what is there."""
    ds = csipos.Dataset(str(campaign / "test.h5"))
    rows, header = ds.read(), ds.header
    target = tmp_path / "kept.h5"
    target.write_bytes(b"not yours")
    (tmp_path / "link.h5").symlink_to(target)
    os.mkfifo(tmp_path / "fifo")
    for path, message in ((tmp_path / "link.h5", "is a symbolic link"), (tmp_path / "fifo", "is not a regular file"),
                          (tmp_path, "is a directory")):
        with pytest.raises(ValueError, match=message):
            csipos.write_dataset(str(path), header, rows)
    assert target.read_bytes() == b"not yours" and (tmp_path / "link.h5").is_symlink()
    assert stat.S_ISFIFO(os.stat(tmp_path / "fifo").st_mode)
    (tmp_path / "sim").mkdir()
    (tmp_path / "sim" / "train.h5").symlink_to(target)
    with pytest.raises(ValueError, match="is a symbolic link"):
        csipos.simulate("lab-los", train=4, test=2, out=str(tmp_path / "sim"))
    assert target.read_bytes() == b"not yours"


def test_simulate_to_files_equals_the_command_line(tmp_path):
    subprocess.run([CLI, "simulate", "--scenario", "lab-los", "--out", str(tmp_path / "cli"), "--train", "12", "--test", "5", "--seed", "9"],
                   check=True, capture_output=True)
    got = csipos.simulate("lab-los", train=12, test=5, seed=9, out=str(tmp_path / "py"))
    assert got["train"] == str(tmp_path / "py" / "train.h5") and got["header"]["scenario"] == "lab-los"
    for split in ("train", "test"):
        same_file_contents(tmp_path / "cli" / f"{split}.h5", tmp_path / "py" / f"{split}.h5")
