#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""NumPy/SciPy + PyTorch peer of csipos end-to-end inference (bench/bench_locate.cpp), written as
a competent user would deploy it: for each sample, the CSI of every AP -> the offset-invariant
autocorrelation per (AP, TX antenna) (autocorr-freq: complex64 throughout, SciPy's FFT, the sign
in float32; the compact isometry of docs/features.md through precomputed index arrays; L2
normalised) -> one probability-map network per (AP, TX) (same widths; BatchNorm folded into the
linear layers, as csipos's deployed form does; batch 1 as torch.addmv per layer and network, or
the four networks stacked as one torch.baddbmm per layer - both measured, the faster kept;
batches as torch.addmm; relu_ in place) -> softmax, expected location and per-axis variance on the grid ->
Gaussian conflation. Same networks count, shapes and grid; the weights are random (timing only).

--threads N sets OpenBLAS's, SciPy's and PyTorch's threads (the bench script reports the best of
1 and 2). Run it with csipos's allocator policy (bench/run_locate_bench.sh sets it).
--check FEATURES compares the peer's features with a `csipos features --type autocorr-freq
--compact --per-tx` file of the same dataset's AP 0 (they must agree to float32 rounding).
Prints one JSON line: batch-1 latency median / p99 [us] and batched positions/s."""
import sys
import os


def _early_threads():
    # BLAS reads its thread count when NumPy is imported: take --threads before that.
    for i, a in enumerate(sys.argv):
        if a == "--threads" and i + 1 < len(sys.argv):
            return sys.argv[i + 1]
        if a.startswith("--threads="):
            return a.split("=", 1)[1]
    return "2"


THREADS = int(_early_threads())
os.environ["OPENBLAS_NUM_THREADS"] = os.environ["OMP_NUM_THREADS"] = str(THREADS)
import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402

import h5py  # noqa: E402
import numpy as np  # noqa: E402
import scipy.fft as sfft  # noqa: E402
import torch  # noqa: E402

from nn_peer import folded_forward, folded_layers, make_net  # noqa: E402


class autocorr_freq_compact:
    """Per-TX compact autocorr-freq features of H [B, W, MR, MT] -> [B, MT, 2 MR * 2 C] float32."""

    def __init__(self, w, mr, taps):
        self.mr, self.w = mr, w
        tau = np.r_[np.arange(0, taps), np.arange(-taps, 0)]
        self.cols = tau % w                                     # source index tau mod W (column order: tau mod 2C)
        self.sign = ((-1.0) ** tau * w).astype(np.float32)      # R = W (-1)^tau IDFT(q)[tau mod W]
        rows, cols = 2 * mr, 2 * taps
        f = np.arange(rows * cols)
        partner = ((rows - f // cols) % rows) * cols + (cols - f % cols) % cols
        keep_re = (f < partner) | (f == partner)
        self.re = f[keep_re]
        self.re_scale = np.where(f[keep_re] == partner[keep_re], 1.0, np.sqrt(2.0)).astype(np.float32)
        self.im = f[f < partner]
        self.rows = rows

    def __call__(self, H):
        B, W, mr, mt = H.shape
        Ht = H.transpose(0, 3, 2, 1)                             # [B, MT, MR, W]
        q = np.zeros((B, mt, self.rows, W), np.complex64)
        for kappa in range(-(mr - 1), mr):
            lo, hi = max(0, -kappa), min(mr, mr - kappa)
            q[:, :, kappa % self.rows] = np.einsum("bmrw,bmrw->bmw", Ht[:, :, lo:hi],
                                                   np.conj(Ht[:, :, lo + kappa:hi + kappa]))
        x = sfft.ifft(q, axis=-1, workers=THREADS)
        R = (x[..., self.cols] * self.sign).reshape(B, mt, -1)
        n_re = len(self.re)
        f = np.empty((B, mt, n_re + len(self.im)), np.float32)
        np.multiply(R.real[..., self.re], self.re_scale, out=f[..., :n_re])
        np.multiply(R.imag[..., self.im], np.float32(np.sqrt(2.0)), out=f[..., n_re:])
        f /= np.sqrt(np.einsum("bmi,bmi->bm", f, f))[..., None]
        return f


def forward_batch(layers, x):
    for w, b, relu in layers:
        x = torch.addmm(b, x, w.t())
        if relu:
            x.relu_()
    return torch.softmax(x, 1)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", required=True)
    ap.add_argument("--hidden", type=int, nargs=5, default=[1024, 512, 512, 256, 256])
    ap.add_argument("--grid", type=int, default=22)
    ap.add_argument("--taps", type=int, default=64)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--calls", type=int, default=600)
    ap.add_argument("--batch", type=int, default=1024)
    ap.add_argument("--check")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(1)
    with h5py.File(args.data) as f:
        aps = sorted(f["ap"].keys(), key=int)
        # h5py reads the {r, i} compound as complex64 directly.
        csi = [np.ascontiguousarray(f["ap"][a]["csi"][: max(args.batch, 512)]).astype(np.complex64) for a in aps]
        lo, hi = f.attrs["area_min_m"], f.attrs["area_max_m"]
    _, w, mr, mt = csi[0].shape
    features = autocorr_freq_compact(w, mr, args.taps)
    if args.check:
        with h5py.File(args.check) as f:
            ref = np.asarray(f["features"][:64])
        ours = features(csi[0][:64]).reshape(ref.shape)
        err = np.abs(ours - ref).max()
        assert err < 1e-5, f"locate_peer: features differ from '{args.check}' by {err:.2e}"
        print(f"locate_peer: features equal csipos's to {err:.1e}")
        return
    n_features = features(csi[0][:1]).shape[2]
    k = args.grid
    gx, gy = np.meshgrid(np.linspace(lo[0], hi[0], k), np.linspace(lo[1], hi[1], k))
    grid = torch.from_numpy(np.stack([gx.ravel(), gy.ravel()], 1).astype(np.float32))   # [K, 2]
    moments = torch.cat([grid, grid * grid], 1)                                        # [K, 4]
    nets = []
    for _ in range(len(csi) * mt):
        n = make_net(n_features, args.hidden, k * k)
        n.eval()
        nets.append(folded_layers(n))

    def conflate(mu, var):                                      # [nets, B, 2] each
        w = 1.0 / np.maximum(var, 1e-6)
        return (mu * w).sum(0) / w.sum(0)

    def locate_one(r):  # one network at a time: 6 addmv each
        mus, variances = [], []
        for b, H in enumerate(csi):
            f = torch.from_numpy(features(H[r:r + 1])[0])
            for m in range(mt):
                s = moments.t().mv(folded_forward(nets[b * mt + m], f[m])).double().numpy()  # E[x], E[y], E[x^2], E[y^2]
                mus.append(s[:2])
                variances.append(s[2:] - s[:2] ** 2)
        return conflate(np.stack(mus)[:, None], np.stack(variances)[:, None])

    # The networks have one shape: stacked, each layer is one baddbmm for all of them, and the
    # APs' CSI one feature call.
    stacked = [(torch.stack([n[i][0] for n in nets]), torch.stack([n[i][1] for n in nets]).unsqueeze(2), nets[0][i][2])
               for i in range(len(nets[0]))]

    def locate_one_stacked(r):
        f = torch.from_numpy(features(np.stack([H[r] for H in csi])).reshape(len(nets), -1, 1))  # [nets, F, 1]
        x = f
        for w, b, relu in stacked:
            x = torch.baddbmm(b, w, x)
            if relu:
                x.relu_()
        s = torch.softmax(x[:, :, 0], 1).mm(moments).double().numpy()  # [nets, 4]
        return conflate(s[:, None, :2], s[:, None, 2:] - s[:, None, :2] ** 2)

    def locate_batch(rows):
        mus, variances = [], []
        for b, H in enumerate(csi):
            f = torch.from_numpy(features(H[rows]))
            for m in range(mt):
                s = forward_batch(nets[b * mt + m], f[:, m]).mm(moments).double().numpy()
                mus.append(s[:, :2])
                variances.append(s[:, 2:] - s[:, :2] ** 2)
        return conflate(np.stack(mus), np.stack(variances))

    n_rows = min(512, csi[0].shape[0])

    def latencies(fn, calls):
        for i in range(30):
            fn(i % n_rows)
        out = []
        for i in range(calls):
            t0 = time.perf_counter()
            fn(i % n_rows)
            out.append(time.perf_counter() - t0)
        return sorted(out)

    with torch.no_grad():
        assert np.allclose(locate_one(3), locate_one_stacked(3), rtol=1e-4, atol=1e-4)
        # A user deploys the faster form: each measured, the better median kept.
        variants = {"per-net": latencies(locate_one, args.calls), "stacked": latencies(locate_one_stacked, args.calls)}
        form = min(variants, key=lambda k: variants[k][len(variants[k]) // 2])
        lat = variants[form]
        batch = min(args.batch, csi[0].shape[0])
        locate_batch(slice(0, batch))
        t0 = time.perf_counter()
        reps = 0
        while time.perf_counter() - t0 < 2.0 or reps < 2:
            locate_batch(slice(0, batch))
            reps += 1
        rate = reps * batch / (time.perf_counter() - t0)
    print(json.dumps({"networks": len(nets), "features_per_net": n_features, "threads": args.threads, "batch1_form": form,
                      "batch1_per_net_median_us": 1e6 * variants["per-net"][args.calls // 2],
                      "batch1_stacked_median_us": 1e6 * variants["stacked"][args.calls // 2],
                      "latency_median_us": 1e6 * lat[len(lat) // 2],
                      "latency_p99_us": 1e6 * lat[int(0.99 * (len(lat) - 1))],
                      "batch": batch, "positions_per_s": rate}))


if __name__ == "__main__":
    main()
