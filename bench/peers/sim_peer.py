#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""NumPy peer of the csipos simulator: the same geometry -> rays -> frequency response ->
impairments -> noise for a scenario JSON (from `csipos simulate --dump-config`), written the way
a careful NumPy user would: vectorised over a batch of packets, rays, antenna pairs and tones.

Prints one JSON line: {"samples_per_s": ..., "samples": N}.
"""
import argparse
import json
import sys
import time

import numpy as np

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


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario-json", required=True)
    ap.add_argument("--samples", type=int, default=2000)
    ap.add_argument("--batch", type=int, default=0,
                    help="packets per vectorised step; 0: as many as keep the phase tensor ~64 MB")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--single", action="store_true",
                    help="complex64 phasors (phase still reduced in float64)")
    args = ap.parse_args()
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
        if args.single:
            # Phase in float64 (it is ~1000 rad), reduced mod 2 pi, then complex64 exp/sum.
            arg = np.mod(-2 * np.pi / C * d[..., None] * f, 2 * np.pi).astype(np.float32)
            phase = np.exp(1j * arg)                                      # complex64
            H = np.einsum("bnmr,bnmrt->btnm", amp.astype(np.complex64), phase)
        else:
            phase = np.exp(-2j * np.pi / C * d[..., None] * f)            # [B, MR, MT, R, T]
            H = np.einsum("bnmr,bnmrt->btnm", amp, phase)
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
    start = time.perf_counter()
    done = 0
    while done < args.samples:
        B = min(args.batch, args.samples - done)
        batch_csi(B)
        done += B
    elapsed = time.perf_counter() - start
    print(json.dumps({"samples_per_s": done / elapsed, "samples": done}))


if __name__ == "__main__":
    main()
