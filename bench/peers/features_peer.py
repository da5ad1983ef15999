#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""NumPy peer of csipos feature extraction (MR = 4, MT = 2, VHT80, C = 64), vectorised over a
batch the way a careful NumPy user would write it: the LS transform as one complex64 matmul
(OpenBLAS), the autocorrelation as a zero-padded 2-D FFT, then [Re; Im] and L2 normalisation.

Prints one JSON line per feature type: {"type": ..., "samples_per_s": ...}.

File to file (what `csipos features --in --out` does): --in DATASET --out FEATURES --type T reads
/ap/0/csi with h5py in batches, computes the features and writes them with their positions and
source rows to an HDF5 file, and prints {"type": T, "rows": N, "seconds": ...} timed from the
start of the script (imports included, as a user pays them).
"""
import sys
import time as _time
_START = _time.perf_counter()
import argparse
import json
import time

import numpy as np

W, MR, MT, C = 256, 4, 2, 64
S = np.r_[np.arange(-122, -1), np.arange(2, 123)]          # trained subcarrier numbers
USED = S + W // 2


def ls_operator(first_tap=0):
    k = first_tap + np.arange(C)
    D = np.exp(-2j * np.pi * np.outer(S, k) / W)
    return np.linalg.pinv(D).astype(np.complex64)          # [C, |Omega|]


def taps_ls(H, P):                                           # H [B, W, MR, MT]
    B = H.shape[0]
    X = np.ascontiguousarray(H[:, USED].transpose(0, 3, 2, 1)).reshape(-1, len(USED))
    return (X @ P.T).reshape(B, MT, MR, C)                   # one cgemm for the batch


def taps_ifft(H):
    Hc = np.zeros_like(H)
    Hc[:, USED] = H[:, USED]
    x = np.fft.ifft(Hc, axis=1)[:, :C]                       # = (1/W) sum h e^{+j2pi i k/W}
    x = x * ((-1.0) ** np.arange(C))[None, :, None, None]
    return x.transpose(0, 3, 2, 1).astype(np.complex64)


def autocorr(T):                                             # [B, MT, MR, C]
    B = T.shape[0]
    P = np.zeros((B, MT, 2 * MR, 2 * C), np.complex64)
    P[:, :, :MR, :C] = T
    F = np.fft.fft2(P)
    R = np.conj(np.fft.ifft2(np.abs(F) ** 2))               # ifft2 includes the 1/N
    return R.reshape(B, -1)


def autocorr_freq(H):
    B = H.shape[0]
    out = np.zeros((B, MT, 2 * MR, W), np.complex64)
    for kappa in range(-(MR - 1), MR):
        lo, hi = max(0, -kappa), min(MR, MR - kappa)
        q = np.sum(H[:, :, lo:hi, :] * np.conj(H[:, :, lo + kappa:hi + kappa, :]), axis=2)  # [B, W, MT]
        out[:, :, kappa % (2 * MR), :] = q.transpose(0, 2, 1)
    x = np.fft.ifft(out, axis=-1) * W                       # sum_i q[i] e^{+j2pi i tau/W}
    tau = np.r_[np.arange(0, C), np.arange(-C, 0)]
    R = x[..., tau % W] * ((-1.0) ** tau)
    return R.reshape(B, -1)


def finish(R):
    f = np.concatenate([R.real, R.imag], axis=1).astype(np.float32)
    return f / np.linalg.norm(f, axis=1, keepdims=True)


def beamspace(T):
    Y = np.fft.fft(T, axis=2) / np.sqrt(MR)
    f = np.abs(Y).reshape(T.shape[0], -1).astype(np.float32)
    return f / np.linalg.norm(f, axis=1, keepdims=True)


def file_to_file(args):
    import h5py
    P = ls_operator()
    kinds = {
        "autocorr": lambda H: finish(autocorr(taps_ls(H, P))),
        "autocorr-freq": lambda H: finish(autocorr_freq(H)),
        "beamspace": lambda H: beamspace(taps_ls(H, P)),
    }
    fn = kinds[args.type]
    with h5py.File(args.input, "r") as f, h5py.File(args.output, "w") as g:
        csi, positions = f["ap/0/csi"], f["positions"]
        n = csi.shape[0]
        out = None
        for first in range(0, n, args.batch):
            H = csi[first:first + args.batch]
            feats = fn(H)
            if out is None:
                out = g.create_dataset("features", (n, feats.shape[1]), np.float32)
            out[first:first + len(H)] = feats
        g["positions"] = positions[:]
        g["source_row"] = np.arange(n, dtype=np.int64)
    print(json.dumps({"type": args.type, "rows": n, "seconds": _time.perf_counter() - _START}))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=4096)
    ap.add_argument("--batch", type=int, default=512)
    ap.add_argument("--in", dest="input")
    ap.add_argument("--out", dest="output")
    ap.add_argument("--type", default="autocorr")
    args = ap.parse_args()
    if args.input:
        return file_to_file(args)
    rng = np.random.default_rng(1)
    H = np.zeros((args.batch, W, MR, MT), np.complex64)
    H[:, USED] = (rng.standard_normal((args.batch, len(USED), MR, MT)) +
                  1j * rng.standard_normal((args.batch, len(USED), MR, MT))).astype(np.complex64)
    P = ls_operator()
    kinds = {
        "autocorr_ls": lambda: finish(autocorr(taps_ls(H, P))),
        "autocorr_ifft": lambda: finish(autocorr(taps_ifft(H))),
        "autocorr_freq": lambda: finish(autocorr_freq(H)),
        "beamspace_ls": lambda: beamspace(taps_ls(H, P)),
    }
    for name, fn in kinds.items():
        fn()  # warm-up
        start = time.perf_counter()
        done = 0
        while done < args.samples:
            fn()
            done += args.batch
        rate = done / (time.perf_counter() - start)
        print(json.dumps({"type": name, "samples_per_s": rate}))


if __name__ == "__main__":
    main()
