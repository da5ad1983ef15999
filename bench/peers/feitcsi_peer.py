#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Python peer of csipos's FeitCSI importer, as a competent NumPy user would write it: one
Python loop over the 272-byte record headers (each header's CSI size gives the next record's
offset), then per shape everything vectorised - the int16 pairs of all its records gathered with
one fancy index into a complex64 array [frames, RX, TX, tones], the pilots dropped and the tones
scattered onto the format's centred grid [frames, W, RX, TX].

Prints {"frames_per_s": ...}: the median over repeated passes over the file's bytes in memory,
after a warm-up (csipos: bench_parse bm_feitcsi). --check REF.h5 compares its CSI with csipos's
import of the same file first (csipos import feitcsi ... --out REF.h5)."""
import argparse
import json
import statistics
import struct
import time

import numpy as np

# (format, width MHz) -> (W, reported subcarrier numbers, pilot subcarrier numbers): the tone
# plans of csipos/capture/feitcsi.h for the two benchmarked fixtures.
def band(lo, hi):
    return list(range(-hi, -lo + 1)) + list(range(lo, hi + 1))

def sym(ps):
    return sorted([-p for p in ps] + list(ps))

PLANS = {
    (3, 80): (256, band(2, 122), sym([11, 39, 75, 103])),
    (4, 160): (2048, list(range(-1012, -514)) + list(range(-509, -11)) + list(range(12, 510)) + list(range(515, 1013)),
               sorted([c + s * q for q in (24, 92, 158, 226, 266, 334, 400, 468) for c in (-512, 512) for s in (-1, 1)])),
}


def parse(raw):
    header = struct.Struct("<I4xI")
    offs, shapes = [], []
    off, n = 0, len(raw)
    while off + 272 <= n:
        size, _ = header.unpack_from(raw, off)
        nrx, ntx = raw[off + 46], raw[off + 47]
        tones, = struct.unpack_from("<I", raw, off + 52)
        rate, = struct.unpack_from("<I", raw, off + 92)
        if off + 272 + size > n:
            break
        offs.append(off + 272)
        shapes.append((nrx, ntx, tones, (rate >> 8) & 7, 20 << ((rate >> 11) & 7)))
        off += 272 + size
    data = np.frombuffer(raw, dtype="<i2")
    out = {}
    for shape in set(shapes):
        nrx, ntx, tones, fmt, width = shape
        w, reported, pilots = PLANS[(fmt, width)]
        idx = [o for o, s in zip(offs, shapes) if s == shape]
        count = nrx * ntx * tones
        start = np.asarray(idx) // 2
        pairs = data[start[:, None] + np.arange(2 * count)[None, :]].astype(np.float32)
        z = (pairs[:, 0::2] + 1j * pairs[:, 1::2]).astype(np.complex64).reshape(len(idx), nrx, ntx, tones)
        keep = ~np.isin(reported, pilots)
        grid = np.zeros((len(idx), w, nrx, ntx), np.complex64)
        cols = np.asarray(reported)[keep] + w // 2
        grid[:, cols] = np.transpose(z[..., keep], (0, 3, 1, 2))
        out[shape] = grid
    return out, len(offs)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--file", required=True)
    ap.add_argument("--check")
    ap.add_argument("--passes", type=int, default=30)
    a = ap.parse_args()
    raw = open(a.file, "rb").read()
    if a.check:
        import h5py
        got, _ = parse(raw)
        (grid,) = got.values()
        with h5py.File(a.check) as f:
            ref = f["ap/0/csi"][()]
        assert ref.shape == grid.shape and np.array_equal(ref, grid), "the peer's CSI differs from csipos's"
    parse(raw)  # warm-up
    rates = []
    for _ in range(a.passes):
        t = time.perf_counter()
        _, frames = parse(raw)
        rates.append(frames / (time.perf_counter() - t))
    print(json.dumps({"frames_per_s": statistics.median(rates)}))


main()
