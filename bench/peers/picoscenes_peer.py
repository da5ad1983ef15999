#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Python peer of csipos's PicoScenes importer for AX200/AX210 files, as a competent NumPy user
would write it: one Python loop over the frames and their segments (each length gives the next
offset; the CSI segment's header gives the frame's shape and where its int16 pairs start), then
per shape everything vectorised - the pairs of all its frames gathered with one fancy index into
complex64 [frames, RX, TX, tones], the pilots dropped and the tones scattered onto the format's
centred grid [frames, W, RX, TX]. Like csipos it keeps the shape of most frames.

Prints {"frames_per_s": ...}: the median over repeated passes over the file's bytes in memory,
after a warm-up (csipos: bench_parse bm_picoscenes). --check REF.h5 compares its CSI with
csipos's import of the same file first (csipos import picoscenes ... --out REF.h5)."""
import argparse
import collections
import json
import statistics
import struct
import time

import numpy as np


def band(lo, hi):
    return list(range(-hi, -lo + 1)) + list(range(lo, hi + 1))


def sym(ps):
    return sorted([-p for p in ps] + list(ps))


# (packet format, width MHz, tones) -> (W, reported subcarrier numbers, pilots): csipos/capture/intel_mvm.h.
PLANS = {
    (0, 20, 52): (64, band(1, 26), sym([7, 21])),
    (1, 20, 56): (64, band(1, 28), sym([7, 21])),
    (2, 20, 56): (64, band(1, 28), sym([7, 21])),
}
U32 = struct.Struct("<I")
CSI_V4 = struct.Struct("<HBbHQ8x4xHBBBHBhI")  # device .. buffer length, sampling rate and tone spacing skipped


def parse(raw):
    n, off = len(raw), 0
    frames = []  # (shape, data offset, clock)
    while off + 4 <= n:
        length, = U32.unpack_from(raw, off)
        end = off + 4 + length
        if end > n:
            break
        pos, nseg = off + 11, raw[off + 10]
        clock, shape, data = None, None, None
        for _ in range(nseg):
            seg_len, = U32.unpack_from(raw, pos)
            name_len = raw[pos + 4]
            name = raw[pos + 5:pos + 5 + name_len]
            payload = pos + 5 + name_len + 2
            if name == b"MVMExtra\0":
                clock, = U32.unpack_from(raw, payload + 2 + 88)
            elif name == b"CSI\0":
                dev, _fw, fmt, cbw, carrier, tones, ntx, nrx, _ess, _ncsi, _ant, _off, blen = CSI_V4.unpack_from(raw, payload)
                shape, data = (fmt, cbw, tones, nrx, ntx, carrier), payload + CSI_V4.size
            pos += 4 + seg_len
        if shape is not None:
            frames.append((shape, data, clock))
        off = end
    counts = collections.Counter(s for s, _, _ in frames)
    shape = max(counts, key=lambda s: counts[s])  # the dominant shape (ties: first seen, as csipos)
    fmt, cbw, tones, nrx, ntx, _ = shape
    w, reported, pilots = PLANS[(fmt, cbw, tones)]
    starts = np.asarray([d for s, d, _ in frames if s == shape])
    clock = np.asarray([c for s, _, c in frames if s == shape], np.uint32)
    count = nrx * ntx * tones
    # the bytes of every frame of the shape at once, as int16 pairs (the offsets may be odd)
    b = np.frombuffer(raw, dtype=np.uint8)[starts[:, None] + np.arange(4 * count)[None, :]]
    pairs = np.ascontiguousarray(b).view("<i2").astype(np.float32)
    z = (pairs[:, 0::2] + 1j * pairs[:, 1::2]).astype(np.complex64).reshape(len(starts), nrx, ntx, tones)
    keep = ~np.isin(reported, pilots)
    grid = np.zeros((len(starts), w, nrx, ntx), np.complex64)
    grid[:, np.asarray(reported)[keep] + w // 2] = np.transpose(z[..., keep], (0, 3, 1, 2))
    t = np.cumsum(np.concatenate([[float(clock[0])], np.diff(clock).astype(np.uint32).astype(np.float64)])) * 1e-6
    return grid, t, len(frames)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--file", required=True)
    ap.add_argument("--check")
    ap.add_argument("--passes", type=int, default=30)
    a = ap.parse_args()
    raw = open(a.file, "rb").read()
    if a.check:
        import h5py
        grid, _, _ = parse(raw)
        with h5py.File(a.check) as f:
            ref = f["ap/0/csi"][()]
        assert ref.shape == grid.shape and np.array_equal(ref, grid), "the peer's CSI differs from csipos's"
    parse(raw)  # warm-up
    rates = []
    for _ in range(a.passes):
        t = time.perf_counter()
        _, _, frames = parse(raw)
        rates.append(frames / (time.perf_counter() - t))
    print(json.dumps({"frames_per_s": statistics.median(rates)}))


main()
