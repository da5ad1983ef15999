#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Python peer of csipos's Nexmon importer on a 4366c0 capture: read the pcap records with
`struct`, check Ethernet/IPv4/UDP and the Nexmon header, decode the packed floats of all packets
at once with NumPy (vectorised bit fields, exact +-m * 2^e), group by (MAC, sequence, core,
stream) and fftshift - the same output as `csipos import nexmon`. Prints packets/s (best effort
a NumPy user would write: one vectorised decode for the whole file)."""
import argparse
import json
import struct
import time

import numpy as np


def parse(raw):
    off, payloads, times = 24, [], []
    while off + 16 <= len(raw):
        sec, usec, incl, _ = struct.unpack_from("<IIII", raw, off)
        pkt = raw[off + 16: off + 16 + incl]
        off += 16 + incl
        if len(pkt) < 42 or pkt[12:14] != b"\x08\x00" or pkt[23] != 17:
            continue
        ip_len = struct.unpack_from(">H", pkt, 16)[0]
        if struct.unpack_from(">H", pkt, 36)[0] != 5500:
            continue
        payload = pkt[42: 14 + ip_len]
        if payload[:4] != b"\x11\x11\x11\x11":
            continue
        payloads.append(payload)
        times.append(sec + 1e-6 * usec)
    n = len(payloads)
    hdr = np.frombuffer(b"".join(p[:18] for p in payloads), np.uint8).reshape(n, 18)
    words = np.frombuffer(b"".join(p[18:18 + 1024] for p in payloads), "<u4").reshape(n, 256)
    e = (words & 0x3f).astype(np.int32)
    e[e >= 32] -= 64
    scale = np.ldexp(1.0, e).astype(np.float32)
    re = ((words >> 18) & 0x7ff).astype(np.float32) * scale
    im = ((words >> 6) & 0x7ff).astype(np.float32) * scale
    re[(words >> 29) & 1 == 1] *= -1
    im[(words >> 17) & 1 == 1] *= -1
    csi = np.fft.fftshift(re + 1j * im, axes=1).astype(np.complex64)
    core_stream = hdr[:, 12].astype(np.int32) | (hdr[:, 13].astype(np.int32) << 8)
    core, stream = (core_stream >> 8) & 7, (core_stream >> 11) & 7
    key = [bytes(h[4:12]) for h in hdr]  # MAC + sequence control
    groups = {}
    for i, k in enumerate(key):
        groups.setdefault(k, []).append(i)
    mr, mt = core.max() + 1, stream.max() + 1
    rows = []
    for k, idx in groups.items():
        if len(idx) != mr * mt:
            continue
        m = np.zeros((256, mr, mt), np.complex64)
        m[:, core[idx], stream[idx]] = csi[idx].T
        rows.append(m)
    return n, np.stack(rows)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--pcap", required=True)
    ap.add_argument("--seconds", type=float, default=2.0)
    args = ap.parse_args()
    raw = open(args.pcap, "rb").read()
    parse(raw)
    done, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < args.seconds:
        n, _ = parse(raw)
        done += n
    print(json.dumps({"packets_per_s": done / (time.perf_counter() - t0)}))


if __name__ == "__main__":
    main()
