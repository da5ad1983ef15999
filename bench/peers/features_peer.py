#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""NumPy/SciPy peer of csipos feature extraction (MR = 4, MT = 2, VHT80, C = 64), written the way
a competent NumPy user would make it fast: vectorised over a batch, complex64/float32 throughout
(SciPy's FFT keeps single precision, where NumPy 1.24 upcasts to complex128), the LS transform as
one complex64 matmul (OpenBLAS), the autocorrelation as a zero-padded 2-D FFT with |F|^2 as
re^2 + im^2, then [Re; Im] and L2 normalisation. --threads N sets OpenBLAS's threads and
scipy.fft's workers (bench scripts report the best of 1 and 2). Run it with the allocator
policy csipos uses (MALLOC_MMAP_THRESHOLD_=268435456 MALLOC_TRIM_THRESHOLD_=536870912
GLIBC_TUNABLES=glibc.malloc.hugetlb=1, set by the bench scripts): the same heap for both sides.

Prints one JSON line per feature type: {"type": ..., "samples_per_s": ..., "threads": N}.

File to file (what `csipos features --in --out` does): --in DATASET --out FEATURES --type T reads
/ap/0/csi with h5py in batches, computes the features and writes them with their positions and
source rows to an HDF5 file, and prints {"type": T, "rows": N, "seconds": ...} timed from the
start of the script (imports included, as a user pays them).

--check compares every feature type with the straightforward float64 formulas on random CSI.
"""
import sys
import time as _time
_START = _time.perf_counter()
import argparse
import json
import os
import time


def _early_threads():
    # BLAS reads its thread count when NumPy is imported: take --threads before that.
    for i, a in enumerate(sys.argv):
        if a == "--threads" and i + 1 < len(sys.argv):
            return sys.argv[i + 1]
        if a.startswith("--threads="):
            return a.split("=", 1)[1]
    return "1"


THREADS = int(_early_threads())
os.environ["OPENBLAS_NUM_THREADS"] = str(THREADS)
os.environ["OMP_NUM_THREADS"] = str(THREADS)
import numpy as np  # noqa: E402
import scipy.fft as sfft  # noqa: E402

W, MR, MT, C = 256, 4, 2, 64
S = np.r_[np.arange(-122, -1), np.arange(2, 123)]          # trained subcarrier numbers
USED = S + W // 2


def ls_operator(first_tap=0):
    k = first_tap + np.arange(C)
    D = np.exp(-2j * np.pi * np.outer(S, k) / W)
    return np.ascontiguousarray(np.linalg.pinv(D).astype(np.complex64).T)   # [|Omega|, C]


def taps_ls(H, Pt):                                          # H [B, W, MR, MT] complex64
    B = H.shape[0]
    X = np.ascontiguousarray(H[:, USED].transpose(0, 3, 2, 1)).reshape(-1, len(USED))
    return (X @ Pt).reshape(B, MT, MR, C)                    # one cgemm for the batch


SIGN_C = ((-1.0) ** np.arange(C)).astype(np.float32)


def taps_ifft(H):
    Hc = np.zeros_like(H)
    Hc[:, USED] = H[:, USED]
    x = sfft.ifft(Hc, axis=1, workers=THREADS)[:, :C]        # = (1/W) sum h e^{+j2pi i k/W}, complex64
    x *= SIGN_C[None, :, None, None]
    return x.transpose(0, 3, 2, 1)


def autocorr(T):                                             # [B, MT, MR, C] complex64
    B = T.shape[0]
    P = np.zeros((B, MT, 2 * MR, 2 * C), np.complex64)
    P[:, :, :MR, :C] = T
    F = sfft.fft2(P, workers=THREADS)
    power = F.real * F.real + F.imag * F.imag               # float32
    R = sfft.ifft2(power, workers=THREADS)                  # complex64; the autocorrelation is its conjugate
    return R.reshape(B, -1), -1.0


def autocorr_freq(H):
    B = H.shape[0]
    out = np.zeros((B, MT, 2 * MR, W), np.complex64)
    Ht = H.transpose(0, 3, 2, 1)                             # [B, MT, MR, W]
    for kappa in range(-(MR - 1), MR):
        lo, hi = max(0, -kappa), min(MR, MR - kappa)
        out[:, :, kappa % (2 * MR), :] = np.einsum("bmrw,bmrw->bmw", Ht[:, :, lo:hi], np.conj(Ht[:, :, lo + kappa:hi + kappa]))
    x = sfft.ifft(out, axis=-1, workers=THREADS)             # (1/W) sum_i q[i] e^{+j2pi i tau/W}
    tau = np.r_[np.arange(0, C), np.arange(-C, 0)]
    R = x[..., tau % W] * (W * (-1.0) ** tau).astype(np.float32)
    return R.reshape(B, -1), 1.0


def finish(R_and_sign):
    R, imag_sign = R_and_sign
    n = R.shape[1]
    f = np.empty((R.shape[0], 2 * n), np.float32)
    f[:, :n] = R.real
    np.multiply(R.imag, imag_sign, out=f[:, n:])
    f /= np.sqrt(np.einsum("ij,ij->i", f, f))[:, None]
    return f


def beamspace(T):
    Y = sfft.fft(T, axis=2, workers=THREADS)
    f = np.abs(Y).reshape(T.shape[0], -1)                   # float32; the 1/sqrt(MR) cancels in the norm
    f /= np.sqrt(np.einsum("ij,ij->i", f, f))[:, None]
    return f


def kinds(Pt):
    return {
        "autocorr": lambda H: finish(autocorr(taps_ls(H, Pt))),
        "autocorr-freq": lambda H: finish(autocorr_freq(H)),
        "beamspace": lambda H: beamspace(taps_ls(H, Pt)),
    }


def file_to_file(args):
    import h5py
    fn = kinds(ls_operator())[args.type]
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
    print(json.dumps({"type": args.type, "rows": n, "seconds": _time.perf_counter() - _START, "threads": THREADS}))


def random_csi(batch, seed=1):
    rng = np.random.default_rng(seed)
    H = np.zeros((batch, W, MR, MT), np.complex64)
    H[:, USED] = (rng.standard_normal((batch, len(USED), MR, MT)) +
                  1j * rng.standard_normal((batch, len(USED), MR, MT))).astype(np.complex64)
    return H


def check():
    """Every fast path against the plain float64 definitions (docs/features.md)."""
    H = random_csi(8).astype(np.complex128)
    Pinv = np.linalg.pinv(np.exp(-2j * np.pi * np.outer(S, np.arange(C)) / W))
    T = np.einsum("ks,bsrm->bmrk", Pinv, H[:, USED])         # [B, MT, MR, C]
    P = np.zeros((8, MT, 2 * MR, 2 * C), complex)
    P[:, :, :MR, :C] = T
    R = np.conj(np.fft.ifft2(np.abs(np.fft.fft2(P)) ** 2)).reshape(8, -1)
    ref = np.concatenate([R.real, R.imag], 1)
    ref /= np.linalg.norm(ref, axis=1, keepdims=True)
    fast = kinds(ls_operator())
    assert np.allclose(fast["autocorr"](H.astype(np.complex64)), ref, atol=2e-5), "autocorr"
    # The IFFT taps: t[k] = (1/W) sum_s h[s] exp(+j 2 pi s k / W) over the trained subcarriers s.
    Ti = np.einsum("ks,bsrm->bmrk", np.exp(2j * np.pi * np.outer(np.arange(C), S) / W) / W, H[:, USED])
    Pi = np.zeros((8, MT, 2 * MR, 2 * C), complex)
    Pi[:, :, :MR, :C] = Ti
    Ri = np.conj(np.fft.ifft2(np.abs(np.fft.fft2(Pi)) ** 2)).reshape(8, -1)
    ref_i = np.concatenate([Ri.real, Ri.imag], 1)
    ref_i /= np.linalg.norm(ref_i, axis=1, keepdims=True)
    assert np.allclose(finish(autocorr(taps_ifft(H.astype(np.complex64)))), ref_i, atol=2e-5), "autocorr ifft"
    Y = np.abs(np.fft.fft(T, axis=2)).reshape(8, -1)
    assert np.allclose(fast["beamspace"](H.astype(np.complex64)), Y / np.linalg.norm(Y, axis=1, keepdims=True), atol=2e-5)
    q = np.zeros((8, MT, 2 * MR, W), complex)
    Ht = H.transpose(0, 3, 2, 1)
    for kappa in range(-(MR - 1), MR):
        lo, hi = max(0, -kappa), min(MR, MR - kappa)
        q[:, :, kappa % (2 * MR), :] = (Ht[:, :, lo:hi] * np.conj(Ht[:, :, lo + kappa:hi + kappa])).sum(2)
    tau = np.r_[np.arange(0, C), np.arange(-C, 0)]
    x = np.fft.ifft(q, axis=-1) * W
    Rf = (x[..., tau % W] * (-1.0) ** tau).reshape(8, -1)
    ref = np.concatenate([Rf.real, Rf.imag], 1)
    ref /= np.linalg.norm(ref, axis=1, keepdims=True)
    assert np.allclose(fast["autocorr-freq"](H.astype(np.complex64)), ref, atol=2e-5), "autocorr-freq"
    print("features_peer: fast paths equal the float64 definitions")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=4096)
    ap.add_argument("--batch", type=int, default=256)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--in", dest="input")
    ap.add_argument("--out", dest="output")
    ap.add_argument("--type", default="autocorr")
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args()
    if args.check:
        return check()
    if args.input:
        return file_to_file(args)
    H = random_csi(args.batch)
    Pt = ls_operator()
    fast = kinds(Pt)
    runs = {
        "autocorr_ls": lambda: fast["autocorr"](H),
        "autocorr_ifft": lambda: finish(autocorr(taps_ifft(H))),
        "autocorr_freq": lambda: fast["autocorr-freq"](H),
        "beamspace_ls": lambda: fast["beamspace"](H),
    }
    for name, fn in runs.items():
        fn()  # warm-up: FFT plans, BLAS buffers, first-touch pages
        best = 0.0
        for _ in range(3):  # best of three passes over --samples rows
            start = time.perf_counter()
            done = 0
            while done < args.samples:
                fn()
                done += args.batch
            best = max(best, done / (time.perf_counter() - start))
        print(json.dumps({"type": name, "samples_per_s": best, "threads": THREADS}))


if __name__ == "__main__":
    main()
