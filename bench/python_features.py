#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""csipos.features from Python (the module in PYTHONPATH) on the array bench_features uses: 1,024
packets of VHT80 4 x 2 CSI, random on the trained tones. Prints one JSON line per feature type,
{"type", "samples_per_s", "threads", "out"}: the median of 5 timed passes of 8 calls each,
after a warm-up call (as Google Benchmark's iterations are timed after its own), writing into a
reused out= array and into a fresh one per call."""
import json
import statistics
import sys
import time

import numpy as np

import csipos

W, MR, MT = 256, 4, 2
USED = np.r_[np.arange(-122, -1), np.arange(2, 123)] + W // 2
threads = int(sys.argv[1]) if len(sys.argv) > 1 else 2
rng = np.random.default_rng(1)
csi = np.zeros((1024, W, MR, MT), np.complex64)
csi[:, USED] = (rng.standard_normal((1024, len(USED), MR, MT)) + 1j * rng.standard_normal((1024, len(USED), MR, MT))).astype(np.complex64)
for name, kwargs in [("autocorr_ls", dict(type="autocorr")), ("autocorr_ifft", dict(type="autocorr", delay="ifft")),
                     ("autocorr_freq", dict(type="autocorr-freq")), ("beamspace_ls", dict(type="beamspace"))]:
    out, _ = csipos.features(csi, **kwargs, threads=threads)
    for reuse in (True, False):  # out= reused (a loop's buffer), or a fresh array per call
        rates = []
        for _ in range(5):
            start = time.perf_counter()
            for _ in range(8):
                csipos.features(csi, **kwargs, threads=threads, out=out if reuse else None)
            rates.append(8 * len(csi) / (time.perf_counter() - start))
        print(json.dumps({"type": name, "samples_per_s": statistics.median(rates), "threads": threads, "out": reuse}))
