# SPDX-License-Identifier: MIT
"""The csipos report wire format, version 2 (include/csipos/live/report_message.h,
docs/deploy.md), written a second time in Python from the documentation: the integration tests
publish with it, so the format is checked against its description, not only against itself."""
import struct

import numpy as np


def grid_fingerprint(points):
    """The grid id of points [K, D] (grid/grid_fingerprint.h): FNV-1a over D and the float64 points."""
    points = np.ascontiguousarray(points, "<f8")
    h = 14695981039346656037
    for b in bytes([points.shape[1]]) + points.tobytes():
        h = ((h ^ b) * 1099511628211) & 0xFFFFFFFFFFFFFFFF
    return h or 1


def encode_report(site, ap, device, time_s, sequence, model_id, estimates, maps=None, grid_id=0, version=2, calibrated=False):
    """estimates: [(tx, mean [D], covariance [D, D])]; maps: None or [K] float32 per estimate;
    version 1 has no grid id; calibrated: the networks' covariances are calibrated (flags bit 1)."""
    dims = len(estimates[0][1])
    out = bytearray(b"CSR" + bytes([version]))
    flags = (1 if maps is not None else 0) | (2 if calibrated else 0)
    out += struct.pack("<BBHdIQ", dims, len(estimates), flags, time_s, sequence, model_id)
    if version >= 2:
        out += struct.pack("<Q", grid_id)
    for name in (site, ap, device):
        raw = name.encode("ascii")
        out += struct.pack("<B", len(raw)) + raw
    for tx, mean, cov in estimates:
        cov = np.asarray(cov, np.float64)
        out += struct.pack("<B", tx) + np.asarray(mean, "<f8").tobytes()
        out += cov[np.triu_indices(dims)].astype("<f8").tobytes()
    if maps is not None:
        out += struct.pack("<I", len(maps[0]))
        for m in maps:
            out += np.asarray(m, "<f4").tobytes()
    return bytes(out)


def map_covariance(p, grid):
    """The covariance matrix of a probability map p [K] over grid points [K, D] (Eq. covariancematrix)."""
    p = np.asarray(p, np.float64)
    mu = p @ grid
    d = grid - mu
    return (d * p[:, None]).T @ d
