#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""csipos.features from Python (the module in PYTHONPATH) on the array bench_features uses: 1,024
packets of VHT80 4 x 2 CSI, random on the trained tones. Prints one JSON line per feature type,
{"type", "samples_per_s", "threads", "out"}: the median of 5 timed passes of 8 calls each,
after a warm-up call (as Google Benchmark's iterations are timed after its own), writing into a
reused out= array and into a fresh one per call."""
import json
import os
import statistics
import sys
import time

import numpy as np  # before the peer's module, whose import sets its BLAS thread count

import csipos

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "peers"))
from features_peer import random_csi  # noqa: E402 - the peer's own array, so both time the same input

threads = int(sys.argv[1]) if len(sys.argv) > 1 else 2
csi = random_csi(1024)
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
