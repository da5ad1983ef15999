#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""NumPy peer of the csipos simulator: the same geometry -> rays -> frequency response ->
impairments -> noise for a scenario JSON (from `csipos simulate --dump-config`), written the way
a careful NumPy user would: vectorised over a batch of packets, rays, antenna pairs and tones.

The frequency response H[t] = sum_r a_r exp(-j 2 pi f_t d_r / c) has three forms:
  --variant direct      one exp per (ray, tone), float64;
  --variant single      the same in complex64 (phase reduced in float64);
  --variant factorised  (the fast one a competent user writes) f_t = f_0 + u_t df with the tone
                        offset u = 16 q + p: exp(-j 2 pi f_t d / c) = e0 * A[q] * B[p], two
                        16-entry phase tables per ray (powers of one phasor each, by doubling)
                        and one batched complex64 matmul [16 x R] @ [R x 16] per antenna pair:
                        3 sincos per ray instead of 242.
--threads N sets BLAS's threads (bench scripts report the best of 1 and 2); run it with csipos's
allocator policy (MALLOC_MMAP_THRESHOLD_=268435456 MALLOC_TRIM_THRESHOLD_=536870912
GLIBC_TUNABLES=glibc.malloc.hugetlb=1).
--check asserts the factorised and single forms equal the direct one.

Prints one JSON line: {"samples_per_s": ..., "samples": N, "variant": ..., "threads": N}.
"""
import argparse
import json
import os
import sys
import time


def _early_threads():
    for i, a in enumerate(sys.argv):
        if a == "--threads" and i + 1 < len(sys.argv):
            return sys.argv[i + 1]
    return "1"


os.environ["OPENBLAS_NUM_THREADS"] = os.environ["OMP_NUM_THREADS"] = _early_threads()
import numpy as np  # noqa: E402

C = 299_792_458.0


def vht_tones(bandwidth_hz):
    if round(bandwidth_hz / 1e6) != 80:
        sys.exit("sim_peer: only VHT80 is implemented")
    s = np.r_[np.arange(-122, -1), np.arange(2, 123)]
    return 256, s


def image_lattice(room, max_order):
    """Parities, lattice indices and reflection gains of all images up to max_order."""
    L = np.array(room["size_m"])
    refl = np.array(room["reflection"])
    rng = np.arange(-max_order, max_order + 1)
    p = np.array(np.meshgrid([0, 1], [0, 1], [0, 1], indexing="ij")).reshape(3, -1).T
    m = np.array(np.meshgrid(rng, rng, rng, indexing="ij")).reshape(3, -1).T
    P = np.repeat(p, len(m), axis=0)
    M = np.tile(m, (len(p), 1))
    low = np.abs(M - P)
    high = np.abs(M)
    order = (low + high).sum(axis=1)
    keep = order <= max_order
    P, M, low, high = P[keep], M[keep], low[keep], high[keep]
    gain = np.prod(refl[0::2] ** low * refl[1::2] ** high, axis=1)
    return P, M, L, gain, low, high


def fresnel_gain(room, u, low, high):
    """Per-image product of Fresnel coefficients (walls TE, floor/ceiling TM, as csipos's
    `fresnel` model) for unfolded directions u [B, I, 3]."""
    eps = np.array(room["permittivity"])
    c = np.abs(u) / np.linalg.norm(u, axis=-1, keepdims=True)              # [B, I, 3]
    root_lo = np.sqrt(np.maximum(eps[0::2] - (1 - c ** 2), 0))
    root_hi = np.sqrt(np.maximum(eps[1::2] - (1 - c ** 2), 0))
    te = lambda e, r: (c - r) / (c + r)
    tm = lambda e, r: (e * c - r) / (e * c + r)
    g_lo = np.where([True, True, False], te(eps[0::2], root_lo), tm(eps[0::2], root_lo))
    g_hi = np.where([True, True, False], te(eps[1::2], root_hi), tm(eps[1::2], root_hi))
    return np.prod(g_lo ** low * g_hi ** high, axis=-1)                     # [B, I]


def cluster_rays(sc, ap, rng):
    """Ray geometry of the same size as csipos's cluster component (clusters x rays, first and
    last bounce inside the room, a middle length, fixed amplitude and phase): the same work per
    packet; the peer does not reproduce the 38.901 draw itself."""
    c = sc.get("clusters", {})
    if not c.get("enabled", False):
        return None
    n = c["num_clusters"] * c["rays_per_cluster"]
    L = np.array(sc["room"]["size_m"])
    first = rng.uniform(0.1, 1, (n, 3)) * L
    last = rng.uniform(0.1, 1, (n, 3)) * L
    mid = np.linalg.norm(first - last, axis=1) + rng.exponential(3.0, n)
    lam = C / sc["carrier_hz"]
    amp = lam / (4 * np.pi * 3.0) * 10 ** (c["power_db"] / 20) / np.sqrt(n) * np.exp(1j * rng.uniform(0, 2 * np.pi, n))
    ref = np.linalg.norm(first - ap, axis=1) + mid + np.linalg.norm(last - ap, axis=1)
    return first, last, mid, amp, ref


def response(amp, d, f, variant):
    """H [B, T, MR, MT] = sum_r amp exp(-j 2 pi f_t d / c) for amp, d [B, MR, MT, R], tones f [T]."""
    if variant == "direct":
        phase = np.exp(-2j * np.pi / C * d[..., None] * f)            # [B, MR, MT, R, T]
        return np.einsum("bnmr,bnmrt->btnm", amp, phase)
    if variant == "single":
        # Phase in float64 (it is ~1000 rad), reduced mod 2 pi, then complex64 exp/sum.
        arg = np.mod(-2 * np.pi / C * d[..., None] * f, 2 * np.pi).astype(np.float32)
        phase = np.exp(1j * arg)                                      # complex64
        return np.einsum("bnmr,bnmrt->btnm", amp.astype(np.complex64), phase)
    # Factorised: f_t = f[0] + u_t df, u = 16 q + p.
    df = np.min(np.diff(f))                                           # the tone spacing (f skips the DC tones)
    u = np.rint((f - f[0]) / df).astype(int)
    Q = int(u.max()) // 16 + 1
    k = -2 * np.pi / C * d                                            # [B, MR, MT, R], rad per Hz

    def cis(x):  # complex64 phasor of a float64 phase (reduced first: it is ~1000 rad)
        r = np.mod(x, 2 * np.pi).astype(np.float32)
        out = np.empty(r.shape, np.complex64)
        out.real = np.cos(r)
        out.imag = np.sin(r)
        return out

    def powers(step, n):  # step^0 .. step^(n-1) along a new first axis, doubling: log2(n) products
        table = np.empty((n,) + step.shape, np.complex64)
        table[0] = 1
        have, square = 1, step
        while have < n:
            m = min(have, n - have)
            np.multiply(table[:m], square, out=table[have:have + m])
            have += m
            square = square * square
        return table

    base = amp.astype(np.complex64) * cis(k * f[0])                   # [B, MR, MT, R]
    A = np.moveaxis(powers(cis(k * (16 * df)), Q), 0, -2)             # [B, MR, MT, Q, R]
    Bp = np.moveaxis(powers(cis(k * df), 16), 0, -1)                  # [B, MR, MT, R, 16]
    G = np.matmul(A * base[..., None, :], Bp)                         # [B, MR, MT, Q, 16]
    H = G.reshape(G.shape[:3] + (Q * 16,))[..., u]                    # [B, MR, MT, T]
    return H.transpose(0, 3, 1, 2)


def check():
    rng = np.random.default_rng(3)
    f = 5.21e9 + np.r_[np.arange(-122, -1), np.arange(2, 123)] * 312.5e3
    d = rng.uniform(1, 40, (3, 4, 2, 50))
    amp = (rng.standard_normal(d.shape) + 1j * rng.standard_normal(d.shape)) / d
    ref = response(amp, d, f, "direct")
    scale = np.abs(ref).max()
    for v in ("single", "factorised"):
        err = np.abs(response(amp, d, f, v) - ref).max() / scale
        assert err < 2e-5, (v, err)
    print("sim_peer: single and factorised responses equal the direct one")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario-json")
    ap.add_argument("--samples", type=int, default=2000)
    ap.add_argument("--batch", type=int, default=0,
                    help="packets per vectorised step; 0: as many as keep the phase tensor ~64 MB")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--variant", choices=["direct", "single", "factorised"], default="factorised")
    ap.add_argument("--single", action="store_true", help="the same as --variant single")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args()
    if args.check:
        return check()
    if not args.scenario_json:
        ap.error("--scenario-json is required")
    if args.single:
        args.variant = "single"
    sc = json.load(open(args.scenario_json))

    W, s = vht_tones(sc["bandwidth_hz"])
    f = sc["carrier_hz"] + s * 312.5e3                      # [T]
    lam = C / sc["carrier_hz"]
    P, M, L, gain, low, high = image_lattice(sc["room"], sc["max_reflection_order"])
    fresnel = sc["room"].get("model", "fixed") == "fresnel"
    a = sc["aps"][0]
    nrx = a["num_rx"]
    spacing = a["antenna_spacing_m"] or lam / 2
    axis = np.array([np.cos(a["array_azimuth_rad"]), np.sin(a["array_azimuth_rad"]), 0.0])
    rx = np.array(a["position_m"]) + np.outer(np.arange(nrx) - (nrx - 1) / 2, axis) * spacing
    ntx = sc["ue"]["num_tx"]
    scat = np.array([q["position_m"] for q in sc["scatterers"]]).reshape(-1, 3)
    rcs = np.array([q["rcs_m2"] for q in sc["scatterers"]])
    sphase = np.array([q["phase_rad"] for q in sc["scatterers"]])
    area = sc["area"]
    people = sc["people"]["count"]
    imp = sc["impairments"]
    rng = np.random.default_rng(args.seed)
    clusters = cluster_rays(sc, np.array(a["position_m"]), rng)

    def batch_csi(B):
        x = rng.uniform(area["x_min"], area["x_max"], B)
        y = rng.uniform(area["y_min"], area["y_max"], B)
        hd = rng.uniform(-np.pi, np.pi, B)
        across = np.stack([-np.sin(hd), np.cos(hd), np.zeros(B)], axis=1)
        centre = np.stack([x, y, np.full(B, sc["ue"]["height_m"])], axis=1)
        tx = centre[:, None, :] + across[:, None, :] * (
            (np.arange(ntx) - (ntx - 1) / 2) * sc["ue"]["antenna_spacing_m"])[None, :, None]  # [B, MT, 3]
        # Image-source rays: image of each UE antenna, distance to each AP antenna.
        sign = 1 - 2 * P                                               # [I, 3]
        img = sign[None, None] * tx[:, :, None, :] + 2 * M[None, None] * L  # [B, MT, I, 3]
        d_img = np.linalg.norm(rx[None, :, None, None, :] - img[:, None], axis=-1)  # [B, MR, MT, I]
        if fresnel:
            # Incidence from the centre-to-centre unfolded line, as csipos.
            img_c = sign[None] * centre[:, None, :] + 2 * M[None] * L              # [B, I, 3]
            g = fresnel_gain(sc["room"], np.array(a["position_m"])[None, None] - img_c, low, high)
            a_img = g[:, None, None, :] * lam / (4 * np.pi) / d_img
        else:
            a_img = gain * lam / (4 * np.pi) / d_img
        # Furniture and people as single-bounce scatterers.
        pp = np.stack([rng.uniform(0.3, L[0] - 0.3, (B, people)),
                       rng.uniform(0.3, L[1] - 0.3, (B, people)),
                       np.full((B, people), 1.2)], axis=-1)
        sp = np.concatenate([np.broadcast_to(scat, (B,) + scat.shape), pp], axis=1)  # [B, S, 3]
        srcs = np.concatenate([rcs, np.full(people, sc["people"]["rcs_m2"])])
        sph = np.concatenate([sphase, 0.7 * (np.arange(people) + 1)])
        d1 = np.linalg.norm(tx[:, :, None, :] - sp[:, None], axis=-1)    # [B, MT, S]
        d2 = np.linalg.norm(sp[:, None] - rx[None, :, None], axis=-1)    # [B, MR, S]
        d_sc = d1[:, None] + d2[:, :, None]                               # [B, MR, MT, S]
        a_sc = lam * np.sqrt(srcs) / (4 * np.pi) ** 1.5 / (d1[:, None] * d2[:, :, None])
        d = np.concatenate([d_img, d_sc], axis=-1)                        # [B, MR, MT, R]
        amp = np.concatenate([a_img, a_sc * np.exp(1j * sph)], axis=-1)
        if clusters is not None:
            first, last, mid, c_amp, ref = clusters
            d1 = np.linalg.norm(tx[:, :, None, :] - first[None, None], axis=-1)   # [B, MT, K]
            d2 = np.linalg.norm(last[None] - rx[:, None], axis=-1)                 # [MR, K]
            d_cl = d1[:, None] + mid + d2[None, :, None]                           # [B, MR, MT, K]
            a_cl = c_amp * ref / d_cl
            d = np.concatenate([d, d_cl], axis=-1)
            amp = np.concatenate([amp, a_cl], axis=-1)
        # Frequency response: H[b, t, n, m] = sum_r amp exp(-j 2 pi f_t d / c).
        H = response(amp, d, f, args.variant)
        # Impairments: timing + SFO linear phase, common phase, AGC gain, then AWGN.
        delay = rng.uniform(0, imp["timing_offset_max_samples"], B) + \
            imp["sfo_slope_std_samples"] * rng.standard_normal(B)
        H = H * np.exp(-2j * np.pi * np.outer(delay, s) / W)[:, :, None, None]
        g = 10 ** (rng.uniform(-0.5, 0.5, B) * imp["agc_range_db"] / 20)
        H = H * (g * np.exp(1j * rng.uniform(0, 2 * np.pi, B)))[:, None, None, None]
        pw = np.mean(np.abs(H) ** 2, axis=(1, 2, 3), keepdims=True)
        sigma = np.sqrt(pw / 10 ** (imp["snr_db"] / 10) / 2)
        H = H + sigma * (rng.standard_normal(H.shape) + 1j * rng.standard_normal(H.shape))
        out = np.zeros((B, W, nrx, ntx), np.complex64)
        out[:, s + W // 2] = H
        return out

    if args.batch <= 0:
        num_rays = len(P) + len(sc["scatterers"]) + people + (0 if clusters is None else len(clusters[0]))
        per_packet = nrx * ntx * num_rays * len(s)
        args.batch = int(np.clip(8_000_000 // per_packet, 1, 128))
    batch_csi(args.batch)  # warm-up: first-touch pages, BLAS buffers
    start = time.perf_counter()
    done = 0
    while done < args.samples:
        B = min(args.batch, args.samples - done)
        batch_csi(B)
        done += B
    elapsed = time.perf_counter() - start
    print(json.dumps({"samples_per_s": done / elapsed, "samples": done, "variant": args.variant,
                      "threads": int(os.environ["OMP_NUM_THREADS"])}))


if __name__ == "__main__":
    main()
