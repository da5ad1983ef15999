#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""NumPy + PyTorch peer of csipos end-to-end inference (bench/bench_locate.cpp): for each sample,
the CSI of every AP -> offset-invariant autocorrelation features per (AP, TX antenna) (NumPy,
as in features_peer.py, compact half, L2-normalised) -> one PyTorch probability-map network
per (AP, TX) (same widths, eval mode, no_grad) -> expected location and per-axis variance ->
Gaussian conflation (NumPy). Same networks count, shapes and thread count; weights are random
(timing only). Prints one JSON line: batch-1 latency median / p99 [us] and batched positions/s.
"""
import argparse
import json
import time

import h5py
import numpy as np
import torch

from nn_peer import make_net


def autocorr_freq_per_tx(H, taps):                     # H [B, W, MR, MT] -> [B, MT, F]
    B, W, mr, mt = H.shape
    out = np.zeros((B, mt, 2 * mr, W), np.complex64)
    for kappa in range(-(mr - 1), mr):
        lo, hi = max(0, -kappa), min(mr, mr - kappa)
        q = np.sum(H[:, :, lo:hi, :] * np.conj(H[:, :, lo + kappa:hi + kappa, :]), axis=2)
        out[:, :, kappa % (2 * mr), :] = q.transpose(0, 2, 1)
    x = np.fft.ifft(out, axis=-1) * W
    tau = np.r_[np.arange(0, taps), np.arange(-taps, 0)]
    R = (x[..., tau % W] * ((-1.0) ** tau)).reshape(B, mt, -1)
    R = R[:, :, : R.shape[2] // 2]                       # the non-redundant half (compact)
    f = np.concatenate([R.real, R.imag], axis=2).astype(np.float32)
    return f / np.linalg.norm(f, axis=2, keepdims=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", required=True)
    ap.add_argument("--hidden", type=int, nargs=5, default=[1024, 512, 512, 256, 256])
    ap.add_argument("--grid", type=int, default=22)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--calls", type=int, default=600)
    ap.add_argument("--batch", type=int, default=1024)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(1)
    with h5py.File(args.data) as f:
        aps = sorted(k for k in f["ap"].keys())
        csi = []
        for a in aps:
            # h5py reads the {r, i} compound as complex64 directly.
            csi.append(np.asarray(f["ap"][a]["csi"][: max(args.batch, 512)]).astype(np.complex64))
        lo, hi = f.attrs["area_min_m"], f.attrs["area_max_m"]
    taps = 64
    mt = csi[0].shape[3]
    probe = autocorr_freq_per_tx(csi[0][:1], taps)
    feats = probe.shape[2]
    k = args.grid
    gx, gy = np.meshgrid(np.linspace(lo[0], hi[0], k), np.linspace(lo[1], hi[1], k))
    grid = np.stack([gx.ravel(), gy.ravel()], 1)
    nets = []
    for _ in range(len(csi) * mt):
        n = make_net(feats, args.hidden, k * k)
        n.eval()
        nets.append(n)

    def locate(rows):
        mus, variances = [], []
        with torch.no_grad():
            for b, H in enumerate(csi):
                f = torch.from_numpy(autocorr_freq_per_tx(H[rows], taps))
                for m in range(mt):
                    p = torch.softmax(nets[b * mt + m](f[:, m]), 1).numpy().astype(np.float64)
                    mu = p @ grid
                    var = p @ grid ** 2 - mu ** 2
                    mus.append(mu)
                    variances.append(np.maximum(var, 1e-6))
        w = 1.0 / np.stack(variances)
        return (np.stack(mus) * w).sum(0) / w.sum(0)

    n_rows = min(512, csi[0].shape[0])
    for i in range(30):
        locate(slice(i % n_rows, i % n_rows + 1))
    lat = []
    for i in range(args.calls):
        r = i % n_rows
        t0 = time.perf_counter()
        locate(slice(r, r + 1))
        lat.append(time.perf_counter() - t0)
    lat.sort()
    batch = min(args.batch, csi[0].shape[0])
    locate(slice(0, batch))
    t0 = time.perf_counter()
    reps = 0
    while time.perf_counter() - t0 < 2.0 or reps < 2:
        locate(slice(0, batch))
        reps += 1
    rate = reps * batch / (time.perf_counter() - t0)
    print(json.dumps({"networks": len(nets), "features_per_net": feats, "threads": args.threads,
                      "latency_median_us": 1e6 * lat[len(lat) // 2],
                      "latency_p99_us": 1e6 * lat[int(0.99 * (len(lat) - 1))],
                      "batch": batch, "positions_per_s": rate}))


if __name__ == "__main__":
    main()
