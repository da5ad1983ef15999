#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""A dataset's rows as the FeitCSI records an AX210 would have written (feitcsi.kuskosoft.com/
csi_format; csipos/capture/feitcsi.h): per AP one file of 272-byte headers and int16 [RX, TX,
tone] pairs on the HE-SU tone plan of the dataset's bandwidth, the pilot tones 0 as the firmware
reports them; plus the ground truth (time on the records' FTM clock, x, y) for `csipos import
feitcsi --gt`. The CSI is scaled to int16 by one factor per file.
   feitcsi_records.py DATASET.h5 OUT_DIR [--mac 02:00:00:00:00:01] [--first-tick N]"""
import argparse
import struct

import h5py
import numpy as np

HE_PILOTS = {  # positive subcarriers of the pilots (HE-SU), mirrored; 160 MHz: around each HE80's centre
    20: [22, 48, 90, 116], 40: [10, 36, 78, 104, 144, 170, 212, 238], 80: [24, 92, 158, 226, 266, 334, 400, 468],
}


def pilots(width):
    if width == 160:
        return sorted(c + s * q for q in HE_PILOTS[80] for c in (-512, 512) for s in (-1, 1))
    return sorted(s * q for q in HE_PILOTS[width] for s in (-1, 1))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dataset")
    ap.add_argument("out")
    ap.add_argument("--mac", default="02:00:00:00:00:01")
    ap.add_argument("--first-tick", type=int, default=4_000_000_000)  # the FTM clock wraps within the first seconds
    a = ap.parse_args()
    mac = bytes(int(x, 16) for x in a.mac.split(":"))
    with h5py.File(a.dataset) as f:
        width = round(f.attrs["bandwidth_hz"] / 1e6)
        w = int(f.attrs["num_subcarriers"])
        used = f["subcarriers_used"][()]
        t = f["time_s"][()]
        xy = f["positions"][()]
        names = [f[f"ap/{b}"].attrs["name"] for b in range(len(f["ap"]))]
        csi = [f[f"ap/{b}/csi"][()] for b in range(len(names))]
    assert w == 256 * width // 20, "not an HE dataset (csipos simulate --format he)"
    reported = used - w // 2  # subcarrier numbers, ascending
    zero = np.isin(reported, pilots(width))
    ticks = (a.first_tick + np.round(t * 320e6).astype(np.int64)) % 2**32
    for name, h in zip(names, csi):
        n, _, mr, mt = h.shape
        z = h[:, used]  # [N, tones, MR, MT]
        z[:, zero] = 0
        scale = 30000 / max(np.abs(z.real).max(), np.abs(z.imag).max())
        z = np.transpose(z, (0, 2, 3, 1))  # [N, MR, MT, tones], as the firmware stores it
        pairs = np.stack([np.round(z.real * scale), np.round(z.imag * scale)], axis=-1).astype("<i2")
        size = 4 * len(reported) * mr * mt
        with open(f"{a.out}/{name}.csi", "wb") as out:
            for i in range(n):
                head = bytearray(272)
                struct.pack_into("<I", head, 0, size)
                struct.pack_into("<I", head, 8, int(ticks[i]))
                head[46], head[47] = mr, mt
                struct.pack_into("<I", head, 52, len(reported))
                head[68:74] = mac
                struct.pack_into("<I", head, 92, (4 << 8) | ({20: 0, 40: 1, 80: 2, 160: 3}[width] << 11) | 7)  # HE, width, MCS 7
                out.write(bytes(head) + pairs[i].tobytes())
    # The import's clock starts at the first reading, unwrapped: the same numbers here.
    clock = (a.first_tick + np.round(t * 320e6)) / 320e6
    with open(f"{a.out}/gt.csv", "w") as g:
        g.write("time,x,y\n")
        for c, (x, y) in zip(clock, xy[:, :2]):
            g.write(f"{c:.9f},{x:.9f},{y:.9f}\n")


main()
