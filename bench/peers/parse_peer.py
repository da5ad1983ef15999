#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Python peer of csipos's Nexmon importer on a 4366c0 capture, as a competent NumPy user would
write it: one Python loop over the pcap record headers (the only sequential step: each record's
length gives the next one's offset), then everything vectorised over the whole capture - the
Ethernet/IPv4/UDP/Nexmon checks on gathered header bytes, the packed-float decode with the sign
as arithmetic and 2^e from its float32 bit pattern, fftshift, and the grouping by (MAC, sequence) with
`np.unique` on the 8 key bytes viewed as one uint64, scattered into [rows, W, MR, MT].

Three timings, each the median over repeated passes after a warm-up pass:
  memory: the capture's bytes already in memory (csipos: bench_parse bm_nexmon_4366c0);
  file:   open + read + parse per pass, from the page cache (csipos: bm_nexmon_4366c0_file);
  --write OUT: one pass, then the CSI and times written with h5py - for process start-to-exit
          timing against `csipos import nexmon` (bench/run_parse_bench.sh times the process).
The peer does slightly less than csipos: it keeps no drop report and takes (MAC, sequence) as
the group key (csipos also splits a group when a (core, stream) repeats); --check compares its
CSI with csipos's import of the same capture first."""
import argparse
import json
import statistics
import struct
import sys
import time

import numpy as np

NEXMON_PORT = 5500
CSI_OFFSET = 42 + 18  # Ethernet 14 + IPv4 20 + UDP 8, then the 18-byte Nexmon header


def record_offsets(raw):
    """(offset of each record's packet bytes, its captured length, its time in s)."""
    offs, lens, times = [], [], []
    off, n = 24, len(raw)
    unpack = struct.Struct("<IIII").unpack_from
    while off + 16 <= n:
        sec, usec, incl, _ = unpack(raw, off)
        if off + 16 + incl > n:
            break
        offs.append(off + 16)
        lens.append(incl)
        times.append(sec + 1e-6 * usec)
        off += 16 + incl
    return np.array(offs, np.int64), np.array(lens, np.int64), np.array(times)


def packet_bytes(buf, offs, nbytes):
    """[len(offs), nbytes] bytes from each offset: a strided view copied once when the records are
    evenly spaced (a capture of one frame size), a gather otherwise."""
    if len(offs) > 1 and (np.diff(offs) == offs[1] - offs[0]).all():
        start, stride = offs[0], offs[1] - offs[0]
        return np.lib.stride_tricks.as_strided(buf[start:], (len(offs), nbytes), (stride, 1)).copy()
    return buf[offs[:, None] + np.arange(nbytes)]


def untrained_tones(width):
    """Centred indices csipos zeroes at 80 MHz: outside subcarriers +-(2..122), and the raw words 0..2
    (PHY status on 2020+ firmware), i.e. subcarriers 0, 1, 2."""
    s = np.arange(width) - width // 2
    return np.flatnonzero((np.abs(s) < 2) | (np.abs(s) > 122) | ((s >= 0) & (s <= 2)))


def check(raw, dataset):
    """The peer's CSI against `csipos import nexmon`'s dataset of the same capture: equal values."""
    import h5py
    _, rows, _ = parse(raw)
    ref = np.asarray(h5py.File(dataset)["ap/0/csi"][:])
    assert ref.shape == rows.shape, f"parse_peer: {rows.shape} rows against csipos's {ref.shape}"
    err = np.abs(rows - ref).max() / np.abs(ref).max()
    assert err < 1e-6, f"parse_peer: CSI differs from '{dataset}' by {err:.2e} of its largest value"
    print(f"parse_peer: CSI equals csipos's import to {err:.1e}", file=sys.stderr)


def parse(raw, width=256):
    buf = np.frombuffer(raw, np.uint8)
    offs, lens, times = record_offsets(raw)
    nbytes = CSI_OFFSET + 4 * width
    offs, times = offs[lens == nbytes], times[lens == nbytes]  # csipos rejects longer CSI too
    head = packet_bytes(buf, offs, CSI_OFFSET)
    port = head[:, 36].astype(np.int32) << 8 | head[:, 37]
    keep = ((head[:, 12] == 8) & (head[:, 13] == 0) & (head[:, 23] == 17) & (port == NEXMON_PORT)
            & (head[:, 42] == 0x11) & (head[:, 43] == 0x11))  # the 2-byte magic (new firmware)
    offs, times, head = offs[keep], times[keep], head[keep]
    n = len(offs)
    words = packet_bytes(buf, offs + CSI_OFFSET, 4 * width).view("<u4").reshape(n, width)
    # 4366c0 packed float: 11-bit mantissas of I and Q with their signs, a shared 6-bit exponent;
    # 2^e built from its float32 bit pattern (a libm ldexp per value would be the slow part).
    w = words.view(np.int32)  # the fields below are at most 11 bits: signed arithmetic is safe
    e = (w << 26) >> 26       # sign-extended exponent
    scale = ((e + 127) << 23).view(np.float32)
    csi = np.empty((n, width), np.complex64)
    csi.real = (((w >> 18) & 0x7ff) * (1 - 2 * ((w >> 29) & 1))).astype(np.float32) * scale
    csi.imag = (((w >> 6) & 0x7ff) * (1 - 2 * ((w >> 17) & 1))).astype(np.float32) * scale
    csi = np.fft.fftshift(csi, axes=1)
    csi[:, untrained_tones(width)] = 0  # DC, guards and the PHY-status words, as csipos does
    core_stream = head[:, 54].astype(np.int32) | (head[:, 55].astype(np.int32) << 8)
    core, stream = (core_stream >> 8) & 7, (core_stream >> 11) & 7
    key = np.ascontiguousarray(head[:, 46:54]).view("<u8").ravel()  # MAC + sequence control
    uniq, first, group, count = np.unique(key, return_index=True, return_inverse=True, return_counts=True)
    mr, mt = int(core.max()) + 1, int(stream.max()) + 1
    rows = np.zeros((len(uniq), width, mr, mt), np.complex64)
    rows[group, :, core, stream] = csi
    complete = np.flatnonzero(count == mr * mt)
    order = complete[np.argsort(first[complete])]  # rows in the order of their first frame
    return n, rows[order], times[first[order]]


def median_rate(fn, seconds):
    fn()  # warm-up
    rates, t_end = [], time.perf_counter() + seconds
    while time.perf_counter() < t_end or len(rates) < 5:
        t0 = time.perf_counter()
        n = fn()
        rates.append(n / (time.perf_counter() - t0))
    return statistics.median(rates)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--pcap", required=True)
    ap.add_argument("--seconds", type=float, default=2.0, help="per timing")
    ap.add_argument("--check", help="compare with this `csipos import nexmon` dataset of the capture and exit")
    ap.add_argument("--write", help="parse once and write the CSI and times to this HDF5 file, then exit")
    args = ap.parse_args()
    if args.write:
        import h5py
        with open(args.pcap, "rb") as f:
            _, csi, t = parse(f.read())
        with h5py.File(args.write, "w") as f:
            f["csi"], f["time_s"] = csi, t
        return
    raw = open(args.pcap, "rb").read()
    if args.check:
        return check(raw, args.check)

    def from_file():
        with open(args.pcap, "rb") as f:
            return parse(f.read())[0]

    print(json.dumps({"memory_packets_per_s": median_rate(lambda: parse(raw)[0], args.seconds),
                      "file_packets_per_s": median_rate(from_file, args.seconds)}))


if __name__ == "__main__":
    main()
