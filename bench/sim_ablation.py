#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Channel ablation: which property of a simulated room sets the positioning error?

Every variant starts from one preset (its full `--dump-config`), changes one thing, and runs the
same pipeline: `csipos simulate` (16,000 training / 4,000 test rows by default), compact
offset-invariant features (`csipos features --type autocorr-freq --compact`, both TX antennas in
one vector), and the straightforward PyTorch peer (bench/peers/train_peer.py: Glorot init, Adam
lr 1e-3 with cosine decay to 0, batch 128, 30 epochs, all rows trained, 22 x 22 probability map).
One training runs at a time (the machine has 2 cores). Results are appended as JSON lines to
OUT/results.jsonl (a variant already there is not run again, so an interrupted run resumes) and
printed as a Markdown table.

  /usr/bin/python3 bench/sim_ablation.py --csipos build/apps/csipos/csipos --out /tmp/ablation \
      [--preset lab-los] [--only NAME ...] [--train 16000 --test 4000 --epochs 30]
"""
import argparse
import copy
import json
import os
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def furniture(config, count, seed, rcs=(0.2, 2.0)):
    """`count` point scatterers in the room outside the robot area grown by 0.2 m (as the
    presets' furniture), heights 0.1-2 m, RCS log-uniform in `rcs`, random phases."""
    rng = np.random.default_rng(seed)
    lx, ly, lz = config["room"]["size_m"]
    a = config["area"]
    out = []
    while len(out) < count:
        p = [rng.uniform(0.1, lx - 0.1), rng.uniform(0.1, ly - 0.1), rng.uniform(0.1, min(2.0, lz - 0.1))]
        if a["x_min"] - 0.2 < p[0] < a["x_max"] + 0.2 and a["y_min"] - 0.2 < p[1] < a["y_max"] + 0.2:
            continue
        out.append({"position_m": p, "rcs_m2": float(rcs[0] * (rcs[1] / rcs[0]) ** rng.uniform()),
                    "phase_rad": float(rng.uniform(0, 2 * np.pi))})
    return out


def merge(base, change):
    """Deep merge of dicts; lists and scalars in `change` replace the base's."""
    out = copy.deepcopy(base)
    for k, v in change.items():
        out[k] = merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def floor_change(base, factor):
    """Scales the floor's reflection by `factor`: its coefficient in a `fixed` room; in a
    `fresnel` room the permittivity whose normal-incidence coefficient is `factor` times the
    floor's (factor 0: permittivity 1, no reflection)."""
    room = base["room"]
    if room.get("model", "fixed") == "fixed":
        refl = room["reflection"]
        return {"room": {"reflection": refl[:4] + [refl[4] * factor] + refl[5:]}}
    eps = room["permittivity"]
    g = factor * (np.sqrt(eps[4]) - 1) / (np.sqrt(eps[4]) + 1)
    return {"room": {"permittivity": eps[:4] + [float(((1 + g) / (1 - g)) ** 2)] + eps[5:]}}


def variants(base):
    """(name, one-line description, change) triples, each changing one thing of `base`."""
    refl = base["room"]["reflection"]
    ap0 = base["aps"][0]
    n_furn = len(base["scatterers"])
    rows = [
        ("baseline", "the preset as shipped", {}),
        ("people-off", "no people walking", {"people": {"count": 0}}),
        ("floor-off", "floor reflection coefficient 0", floor_change(base, 0.0)),
        ("floor-weak", "floor reflection coefficient halved (at normal incidence)", floor_change(base, 0.5)),
        ("ue-fixed-yaw", "UE array keeps one yaw while the robot turns",
         {"ue": {"turns_with_robot": False, "fixed_yaw_rad": 0.0}}),
        ("order-1", "reflection order 1", {"max_reflection_order": 1}),
        ("order-2", "reflection order 2", {"max_reflection_order": 2}),
        ("order-4", "reflection order 4", {"max_reflection_order": 4}),
        ("scatterers-x5", f"{5 * n_furn} point scatterers (x5)", {"scatterers": furniture(base, 5 * n_furn, 5)}),
        ("scatterers-x20", f"{20 * n_furn} point scatterers (x20)", {"scatterers": furniture(base, 20 * n_furn, 20)}),
        ("train-uniform", "training at independent uniform random positions",
         {"train_trajectory": {"kind": "uniform"}}),
        ("test-uniform", "test at held-out uniform random positions (not the VIP path)",
         {"test_trajectory": {"kind": "uniform"}}),
        ("ap-high", "AP at 2.5 m height", {"aps": [merge(ap0, {"position_m": ap0["position_m"][:2] + [2.5]})]}),
        ("ap-corner", "AP in a room corner, array at 45 deg",
         {"aps": [merge(ap0, {"position_m": [0.4, 0.4, ap0["position_m"][2]], "array_azimuth_rad": -0.785398})]}),
        ("vht20", "20 MHz (VHT20)", {"bandwidth_hz": 20e6}),
        ("vht40", "40 MHz (VHT40)", {"bandwidth_hz": 40e6}),
        ("vht160", "160 MHz (VHT160)", {"bandwidth_hz": 160e6}),
        ("impairments-off", "every impairment off (clean CSI)",
         {"impairments": {k: False for k in ("timing_offset", "sampling_rate_offset", "common_phase",
                                              "agc", "noise", "rx_chain_phase")}}),
        ("clusters-off", "no cluster component", {"clusters": {"enabled": False}}),
        ("survey-like", "no people, fixed UE yaw, uniform training and test positions (the set-up of "
         "the independent channels)",
         {"people": {"count": 0}, "ue": {"turns_with_robot": False, "fixed_yaw_rad": 0.0},
          "train_trajectory": {"kind": "uniform"}, "test_trajectory": {"kind": "uniform"}}),
    ]
    return rows


def run(cmd, **kw):
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, **kw)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--csipos", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--preset", default="lab-los")
    ap.add_argument("--config", help="start from this scenario JSON instead of the preset")
    ap.add_argument("--only", nargs="*", help="run only these variants")
    ap.add_argument("--train", type=int, default=16000)
    ap.add_argument("--test", type=int, default=4000)
    ap.add_argument("--epochs", type=int, default=30)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--keep", action="store_true", help="keep the datasets")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    if args.config:
        base = json.load(open(args.config))
    else:
        base = json.loads(subprocess.run([args.csipos, "simulate", "--scenario", args.preset, "--dump-config"],
                                         check=True, capture_output=True, text=True).stdout)
    results_path = os.path.join(args.out, "results.jsonl")
    done = {}
    if os.path.exists(results_path):
        for line in open(results_path):
            r = json.loads(line)
            done[r["variant"]] = r
    for name, what, change in variants(base):
        if args.only and name not in args.only:
            continue
        if name in done:
            continue
        work = os.path.join(args.out, name)
        os.makedirs(work, exist_ok=True)
        cfg = os.path.join(work, "scenario.json")
        with open(cfg, "w") as f:
            json.dump(merge(base, change), f, indent=1)
        t0 = time.perf_counter()
        run([args.csipos, "simulate", "--config", cfg, "--train", str(args.train), "--test", str(args.test),
             "--seed", str(args.seed), "--out", work])
        for part in ("train", "test"):
            run([args.csipos, "features", "--in", f"{work}/{part}.h5", "--out", f"{work}/f{part}.h5",
                 "--type", "autocorr-freq", "--compact"])
        t1 = time.perf_counter()
        peer = subprocess.run([sys.executable, os.path.join(HERE, "peers", "train_peer.py"),
                               "--train-features", f"{work}/ftrain.h5", "--test-features", f"{work}/ftest.h5",
                               "--dataset", f"{work}/train.h5", "--epochs", str(args.epochs),
                               "--schedule", "cosine", "--init", "glorot"],
                              check=True, capture_output=True, text=True).stdout
        r = json.loads(peer.strip().splitlines()[-1])
        r.update(variant=name, what=what, data_s=t1 - t0)
        with open(results_path, "a") as f:
            f.write(json.dumps(r) + "\n")
        done[name] = r
        print(f"{name:<18} {100 * r['mean_m']:6.1f} {100 * r['median_m']:6.1f} {100 * r['p95_m']:6.1f} cm"
              f"  ({r['train_s']:.0f} s)", flush=True)
        if not args.keep:
            for fn in ("train.h5", "test.h5", "ftrain.h5", "ftest.h5"):
                os.remove(os.path.join(work, fn))
    print(f"\n| variant | change | mean / median / p95 [cm] |\n|---|---|---|")
    for name, what, _ in variants(base):
        if name in done:
            r = done[name]
            print(f"| {name} | {what} | {100 * r['mean_m']:.1f} / {100 * r['median_m']:.1f} / {100 * r['p95_m']:.1f} |")


if __name__ == "__main__":
    main()
