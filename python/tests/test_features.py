# SPDX-License-Identifier: MIT
"""csipos.features against `csipos features` on the same rows (bit-identical), its argument
checks, and the GIL released while it runs."""
import os
import subprocess
import threading
import time

import h5py
import numpy as np
import pytest

import csipos

CLI = os.environ["CSIPOS_CLI"]


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    """A small simulated LoS lab (one AP, 4 x 2 antennas, VHT80): its test rows, one row zeroed."""
    d = tmp_path_factory.mktemp("lab")
    subprocess.run([CLI, "simulate", "--scenario", "lab-los", "--out", str(d), "--train", "10", "--test", "70"],
                   check=True, capture_output=True)
    with h5py.File(d / "test.h5", "r+") as f:
        f["ap/0/csi"][5] = 0  # a packet the AP did not hear: not usable, dropped by the CLI
        csi, used, carrier = f["ap/0/csi"][:], f["subcarriers_used"][:], f.attrs["carrier_hz"]
    return d, csi, used.tolist(), float(carrier)


@pytest.mark.parametrize("options", [
    [], ["--type", "autocorr-freq"], ["--type", "beamspace"], ["--delay", "ifft"], ["--compact"], ["--per-tx"],
    ["--taps", "32", "--first-tap", "-4"],
])
def test_features_equal_the_command_line_bit_for_bit(lab, tmp_path, options):
    d, csi, used, carrier = lab
    out = tmp_path / "f.h5"
    subprocess.run([CLI, "features", "--in", str(d / "test.h5"), "--out", str(out), *options], check=True, capture_output=True)
    opt = dict(zip(options[::2], options[1::2])) if "--compact" not in options and "--per-tx" not in options else {}
    kwargs = dict(type=opt.get("--type", "autocorr"), delay=opt.get("--delay", "ls"), taps=int(opt.get("--taps", 0)),
                  first_tap=int(opt.get("--first-tap", 0)), compact="--compact" in options, per_tx="--per-tx" in options)
    for threads in (1, 2):
        values, usable = csipos.features(csi, **kwargs, used=used, carrier_hz=carrier, threads=threads)
        with h5py.File(out) as f:
            expected, rows = f["features"][:], f["source_row"][:]
        assert usable.dtype == np.bool_ and usable.tolist() == [i != 5 for i in range(len(csi))]
        assert np.array_equal(np.flatnonzero(usable), rows)
        assert values.dtype == np.float32 and values[usable].shape == expected.shape
        assert np.array_equal(values[usable], expected), f"{options}, {threads} threads"
        assert not values[5].any()


def test_out_is_written_in_place_and_checked(lab):
    _, csi, used, carrier = lab
    expected, _ = csipos.features(csi, used=used, carrier_hz=carrier)
    out = np.full_like(expected, np.nan)
    values, _ = csipos.features(csi, used=used, carrier_hz=carrier, out=out)
    assert values is out and np.array_equal(out, expected)
    with pytest.raises(ValueError, match=r"out: must be a writeable C-contiguous float32 array of shape \(70, 4096\)"):
        csipos.features(csi, used=used, carrier_hz=carrier, out=np.zeros((70, 10), np.float32))
    with pytest.raises(ValueError, match="got dtype float64"):
        csipos.features(csi, used=used, carrier_hz=carrier, out=np.zeros(expected.shape))
    frozen = np.zeros_like(expected)
    frozen.flags.writeable = False
    with pytest.raises(ValueError, match="out: must be a writeable"):
        csipos.features(csi, used=used, carrier_hz=carrier, out=frozen)
    with pytest.raises(ValueError, match="out: must be a writeable C-contiguous"):
        csipos.features(csi, used=used, carrier_hz=carrier, out=np.zeros((70, 8192), np.float32)[:, ::2])
    with pytest.raises(ValueError, match="got dtype >f4"):
        csipos.features(csi, used=used, carrier_hz=carrier, out=np.zeros(expected.shape, ">f4"))
    shared = np.zeros((70, 256, 4, 2), np.complex64)  # 70 x 4096 float32 fit inside it
    with pytest.raises(ValueError, match="out: shares memory with csi"):
        csipos.features(shared, used=used, carrier_hz=carrier, out=np.frombuffer(shared, np.float32, 70 * 4096).reshape(70, 4096))


def test_bad_arrays_and_options_raise_with_the_reason():
    good = np.ones((3, 256, 4, 2), np.complex64)
    with pytest.raises(TypeError, match="got dtype complex128"):
        csipos.features(good.astype(np.complex128))
    with pytest.raises(TypeError, match="not contiguous"):
        csipos.features(good[:, ::2])
    with pytest.raises(ValueError, match=r"must be \[N, W, MR, MT\], got 3 dimensions"):
        csipos.features(np.ones((3, 256, 4), np.complex64))
    with pytest.raises(ValueError, match="unknown"):
        csipos.features(good, type="wavelets")
    with pytest.raises(ValueError, match=r"^taps = 300; must be in \[1, 242\]"):
        csipos.features(good, taps=300)
    with pytest.raises(ValueError, match="subcarrier index 256"):
        csipos.features(good, used=[1, 256])
    mask = np.zeros(256, bool)
    mask[10:200] = True
    with pytest.raises(ValueError, match=r"used: 256 values of 0 and 1 look like a mask of the tones; give their indices \(numpy.flatnonzero\(mask\)\)"):
        csipos.features(good, used=mask)
    with pytest.raises(ValueError, match="threads = 0"):
        csipos.features(good, threads=0)
    with pytest.raises(ValueError, match=r"threads = 10000; must be in \[1, "):
        csipos.features(good, threads=10000)
    # The carrier enters no feature (delay and antenna space): recorded, not used.
    rng = np.random.default_rng(3)
    varied = (rng.normal(size=good.shape) + 1j * rng.normal(size=good.shape)).astype(np.complex64)
    for kind in ("autocorr", "autocorr-freq", "beamspace"):
        assert np.array_equal(csipos.features(varied, kind, carrier_hz=2.4e9)[0], csipos.features(varied, kind, carrier_hz=5.21e9)[0])
    # A slice that drops an axis is the wrong shape before it is the wrong layout.
    with pytest.raises(ValueError, match=r"must be \[N, W, MR, MT\], got 3 dimensions"):
        csipos.features(good[:, :, :, 0])


def test_threads_calling_with_many_option_sets_get_the_serial_results(lab):
    """More option sets than the module keeps extractors for, from 4 threads at once: every
    result equals the same call made alone (an extractor evicted mid-call stays alive)."""
    _, csi, used, carrier = lab
    sets = [dict(type="autocorr", delay=d, compact=c) for d in ("ls", "ifft") for c in (False, True)]
    sets += [dict(type="beamspace", delay=d) for d in ("ls", "ifft")] + [dict(type="autocorr-freq")]
    serial = [csipos.features(csi, **o, used=used, carrier_hz=carrier)[0] for o in sets]
    results, errors = {}, []

    def work(k):
        try:
            for r in range(3):
                for i, o in enumerate(sets):
                    results[(k, r, i)] = csipos.features(csi, **o, used=used, carrier_hz=carrier)[0]
        except Exception as e:  # noqa: BLE001 - reported below
            errors.append(e)

    workers = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    assert not errors, errors
    assert all(np.array_equal(v, serial[i]) for (_, _, i), v in results.items()) and len(results) == 4 * 3 * len(sets)


def test_the_gil_is_released_while_the_kernel_runs():
    """Python code runs in another thread while features() computes: the other thread's clock
    readings fall inside the middle half of the call. With the GIL held for the whole call, no
    Python code could run between its start and its end."""
    csi = (np.random.default_rng(1).standard_normal((4000, 256, 4, 2)) * (1 + 1j)).astype(np.complex64)
    stamps, done = [], threading.Event()

    def count():
        while not done.is_set():
            stamps.append(time.perf_counter())

    counter = threading.Thread(target=count)
    counter.start()
    time.sleep(0.01)
    t0 = time.perf_counter()
    csipos.features(csi, threads=1)
    t1 = time.perf_counter()
    done.set()
    counter.join()
    quarter = (t1 - t0) / 4
    inside = sum(t0 + quarter < s < t1 - quarter for s in stamps)
    assert inside > 100, f"{inside} readings of the other thread fell inside the call's middle half ({1e3 * (t1 - t0):.0f} ms)"


@pytest.mark.parametrize("scenario_args, importer", [
    (["--bandwidth-mhz", "160", "--format", "he"], None),  # simulated HE-SU 160: W = 2048
    (None, "feitcsi/HESU80_5500.csi"),                       # a real AX210 capture: HE-SU 80, pilots untrained
    (None, "feitcsi/HESU40_5500.csi"),
])
def test_he_features_equal_the_command_line(tmp_path, scenario_args, importer):
    if scenario_args:
        subprocess.run([CLI, "simulate", "--scenario", "lab-los", *scenario_args, "--out", str(tmp_path), "--train", "5", "--test", "12"],
                       check=True, capture_output=True)
        ds = tmp_path / "test.h5"
        with h5py.File(ds) as f:
            csi, used = f["ap/0/csi"][:], f["subcarriers_used"][:].tolist()
            carrier, spacing = float(f.attrs["carrier_hz"]), float(f.attrs["subcarrier_spacing_hz"])
    else:
        path = os.path.join(os.environ.get("CSIPOS_FIXTURES_DIR", ""), importer)
        if not os.path.isfile(path):
            pytest.skip("the reference captures are absent (set CSIPOS_FIXTURES_DIR)")
        ds = tmp_path / "imported.h5"
        subprocess.run([CLI, "import", "feitcsi", "--capture", path, "--carrier-mhz", "5500", "--position", "1", "2", "--out", str(ds)],
                       check=True, capture_output=True)
        r = csipos.import_feitcsi(path, carrier_hz=5.5e9)
        csi, used, carrier, spacing = r["csi"], r["used"], r["carrier_hz"], r["subcarrier_spacing_hz"]
        assert spacing == 78125.0 and r["cp_length"] == r["num_subcarriers"] // 16
    for options in ([], ["--type", "autocorr-freq", "--compact"]):
        out = tmp_path / "f.h5"
        subprocess.run([CLI, "features", "--in", str(ds), "--out", str(out), *options], check=True, capture_output=True)
        values, usable = csipos.features(csi, type="autocorr-freq" if options else "autocorr", compact=bool(options), used=used,
                                         carrier_hz=carrier, subcarrier_spacing_hz=spacing)
        with h5py.File(out) as f:
            assert np.array_equal(values[usable], f["features"][:]), options


def test_he_spacing_is_checked():
    csi = np.zeros((2, 1024, 2, 1), np.complex64)
    with pytest.raises(ValueError, match=r"W = 1024 tones 312.5 kHz apart span 320 MHz; W must be 64, 128, 256 or 512"):
        csipos.features(csi)
    with pytest.raises(ValueError, match="subcarrier_spacing_hz = 100000; must be 312500"):
        csipos.features(csi, subcarrier_spacing_hz=1e5)
    values, _ = csipos.features(csi, subcarrier_spacing_hz=78125)
    assert values.shape[0] == 2
