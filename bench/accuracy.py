#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Accuracy levers, one at a time, csipos beside the straightforward PyTorch peer on the same data
(issue "accuracy at the state of the art"; docs/accuracy.md).

Data: `csipos simulate` of lab-los (one AP, 4 x 2) and livingroom-multipoint (two APs), 16,000
training / 4,000 test rows each (the presets' own random-walk training path and test path). Every
network sees the compact offset-invariant features of one (AP, TX): csipos computes them inside
`csipos train --compact --features autocorr-freq`, the peer reads the same features written by
`csipos features --per-tx --compact --type autocorr-freq`. csipos rows are `csipos train` ->
`predict` -> (`fuse`) -> `evaluate`, timed process start to exit; peer rows are
bench/peers/train_peer.py (Glorot, Adam, cosine to 0, batch 128, all rows, fixed epochs) and
bench/peers/fuse_peer.py. One training at a time (2 cores). Results are appended to
OUT/results.jsonl and a run already there is not repeated, so an interrupted study resumes.

  /usr/bin/python3 bench/accuracy.py --csipos build/apps/csipos/csipos --out /tmp/accuracy [--only NAME ...]
"""
import argparse
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
PY = "/usr/bin/python3"


class study:
    def __init__(self, csipos, out, threads):
        self.csipos, self.out, self.threads = csipos, out, threads
        os.makedirs(out, exist_ok=True)
        self.results_path = os.path.join(out, "results.jsonl")
        self.done = {}
        if os.path.exists(self.results_path):
            for line in open(self.results_path):
                r = json.loads(line)
                self.done[r["name"]] = r

    def run(self, cmd, log):
        t0 = time.perf_counter()
        with open(os.path.join(self.out, log), "w") as f:
            p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=f, text=True)
        if p.returncode != 0:
            sys.exit(f"accuracy.py: {' '.join(cmd)} failed; see {os.path.join(self.out, log)}")
        return p.stdout, time.perf_counter() - t0

    def record(self, r):
        self.done[r["name"]] = r
        with open(self.results_path, "a") as f:
            f.write(json.dumps(r) + "\n")
        print(f"{r['name']:<58} {100 * r['mean_m']:6.2f} / {100 * r['median_m']:6.2f} / {100 * r['p95_m']:6.2f} cm"
              f"  train {r.get('train_s', 0):6.0f} s", flush=True)

    def data(self, scenario, n_aps):
        d = os.path.join(self.out, scenario)
        if not os.path.exists(os.path.join(d, "test.h5")):
            self.run([self.csipos, "simulate", "--scenario", scenario, "--out", d, "--train", "16000", "--test", "4000"],
                     f"{scenario}-simulate.log")
        for split in ("train", "test"):
            for b in range(n_aps):
                f = os.path.join(d, f"{split}-ap{b}.feat.h5")
                if not os.path.exists(f):
                    self.run([self.csipos, "features", "--in", os.path.join(d, f"{split}.h5"), "--out", f, "--ap", str(b),
                              "--per-tx", "--compact", "--type", "autocorr-freq"], f"{scenario}-features.log")
        return d

    def csipos_net(self, name, d, ap, tx, extra=()):
        """csipos train -> predict -> evaluate; the prediction file is kept for fusion."""
        pred = os.path.join(self.out, f"{name}.pred.h5")
        if name in self.done and os.path.exists(pred):
            return pred
        ckpt = os.path.join(self.out, f"{name}.ckpt")
        _, train_s = self.run([self.csipos, "train", "--train", os.path.join(d, "train.h5"), "--out", ckpt,
                               "--ap", str(ap), "--tx", str(tx), "--compact", "--quiet", "--threads", str(self.threads),
                               *extra], f"{name}.log")
        self.run([self.csipos, "predict", "--model", ckpt, "--in", os.path.join(d, "test.h5"), "--out", pred], f"{name}.log")
        self.evaluate(name, pred, d, {"train_s": train_s, "who": "csipos", "args": list(extra)})
        return pred

    def done_pred(self, name):
        return os.path.join(self.out, f"{name}.pred.h5")

    def evaluate(self, name, pred, d, fields):
        js = os.path.join(self.out, f"{name}.json")
        self.run([self.csipos, "evaluate", "--pred", pred, "--truth", os.path.join(d, "test.h5"), "--json", js], f"{name}.log")
        r = json.load(open(js))
        self.record({"name": name, **fields, **{k: r[k] for k in ("mean_m", "median_m", "p95_m")}})

    def csipos_fuse(self, name, d, preds, method, extra=(), train_s=0.0):
        if name in self.done:
            return
        out = os.path.join(self.out, f"{name}.pred.h5")
        self.run([self.csipos, "fuse", "--method", method, *sum((["--pred", p] for p in preds), []), "--out", out, *extra],
                 f"{name}.log")
        self.evaluate(name, out, d, {"train_s": train_s, "who": "csipos", "method": method, "args": list(extra)})

    def peer_net(self, name, d, ap, tx, extra=()):
        maps = os.path.join(self.out, f"{name}.npz")
        if name in self.done and os.path.exists(maps):
            return maps
        out, _ = self.run([PY, os.path.join(HERE, "peers", "train_peer.py"),
                           "--train-features", os.path.join(d, f"train-ap{ap}.feat.h5"),
                           "--test-features", os.path.join(d, f"test-ap{ap}.feat.h5"),
                           "--dataset", os.path.join(d, "train.h5"), "--tx", str(tx), "--schedule", "cosine",
                           "--init", "glorot", "--threads", str(self.threads), "--save-maps", maps, *extra], f"{name}.log")
        r = json.loads(out.strip().splitlines()[-1])
        self.record({"name": name, "who": "peer", "args": list(extra), **{k: r[k] for k in ("mean_m", "median_m", "p95_m", "train_s")}})
        return maps

    def peer_fuse(self, prefix, maps, methods, train_s=0.0, members=1):
        if all(f"{prefix} {m}" in self.done for m in methods):
            return
        out, _ = self.run([PY, os.path.join(HERE, "peers", "fuse_peer.py"), "--maps", *maps, "--methods", *methods,
                           "--members", str(members)],
                          f"{prefix}.log".replace(" ", "_"))
        for line in out.strip().splitlines():
            r = json.loads(line)
            self.record({"name": f"{prefix} {r['method']}", "who": "peer", "train_s": train_s,
                         **{k: r[k] for k in ("mean_m", "median_m", "p95_m")}})


METHODS = [("avg", []), ("prob", []), ("gauss", []), ("gauss-full", []), ("prob", ["--refine", "4"]),
           ("prob", ["--temperature", "2"])]
PEER_METHODS = ["avg", "prob", "gauss", "gauss-full", "prob-refine4", "prob-t2"]


def label(method, extra):
    return method + ("".join("-" + a.lstrip("-") for a in extra) if extra else "")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--csipos", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--only", nargs="*", default=None, help="parts: fusion recipe ensemble augment stack multipoint")
    args = ap.parse_args()
    s = study(os.path.abspath(args.csipos), args.out, args.threads)
    parts = args.only or ["fusion", "recipe", "ensemble", "augment", "stack", "multipoint"]
    lab = s.data("lab-los", 1)
    t = lambda name: s.done[name]["train_s"]
    if "fusion" in parts or "ensemble" in parts:
        # Lever: fusion rules on the two per-TX maps (lab-los, defaults, seed 1).
        c = [s.csipos_net(f"lab csipos tx{m}", lab, 0, m) for m in (0, 1)]
        for method, extra in METHODS:
            s.csipos_fuse(f"lab csipos 2 TX {label(method, extra)}", lab, c, method, extra, t("lab csipos tx0") + t("lab csipos tx1"))
        p = [s.peer_net(f"lab peer tx{m}", lab, 0, m) for m in (0, 1)]
        s.peer_fuse("lab peer 2 TX", p, PEER_METHODS, t("lab peer tx0") + t("lab peer tx1"))
    if "ensemble" in parts:
        # Lever: a test-time ensemble, three seeds per TX, fused by the same rules.
        c = [s.csipos_net(f"lab csipos tx{m} seed{k}" if k > 1 else f"lab csipos tx{m}", lab, 0, m,
                          ["--seed", str(k)] if k > 1 else []) for m in (0, 1) for k in (1, 2, 3)]
        cost = sum(t(n) for n in s.done if n.startswith("lab csipos tx") and s.done[n]["who"] == "csipos" and "epochs" not in n
                   and "batch" not in n and "val" not in n)
        for method, extra in METHODS[:4]:
            s.csipos_fuse(f"lab csipos 3 seeds x 2 TX {label(method, extra)}", lab, c, method, extra, cost)
        s.csipos_fuse("lab csipos 3 seeds TX1 avg", lab, c[:3], "avg", [], sum(t(f"lab csipos tx0{x}") for x in ("", " seed2", " seed3")))
        # The ensemble as a mixture: each TX's three seed maps averaged, then the rule across TX.
        for method, extra in METHODS[:4]:
            s.csipos_fuse(f"lab csipos 3 seeds x 2 TX members {label(method, extra)}", lab, c, method,
                          ["--members", "3", *extra], cost)
        p = [s.peer_net(f"lab peer tx0 seed{k}" if k > 1 else "lab peer tx0", lab, 0, 0, ["--seed", str(k)] if k > 1 else [])
             for k in (1, 2, 3)]
        s.peer_fuse("lab peer 3 seeds TX1", p, ["avg", "prob", "gauss"], sum(t(f"lab peer tx0{x}") for x in ("", " seed2", " seed3")))
        p += [s.peer_net(f"lab peer tx1 seed{k}" if k > 1 else "lab peer tx1", lab, 0, 1, ["--seed", str(k)] if k > 1 else [])
              for k in (1, 2, 3)]
        pcost = sum(t(f"lab peer tx{m}{x}") for m in (0, 1) for x in ("", " seed2", " seed3"))
        s.peer_fuse("lab peer 3 seeds x 2 TX", p, ["avg", "prob", "gauss", "gauss-full"], pcost)
        s.peer_fuse("lab peer 3 seeds x 2 TX members", p, ["avg", "prob", "gauss", "gauss-full"], pcost, members=3)
    if "recipe" in parts:
        # Lever: the recipe, one network (TX1).
        s.csipos_net("lab csipos tx0 batch128 lr1e-3", lab, 0, 0, ["--batch", "128", "--lr", "1e-3"])
        s.csipos_net("lab csipos tx0 all rows (no hold-out)", lab, 0, 0, ["--val-fraction", "0", "--patience", "0"])
        s.csipos_net("lab csipos tx0 80 epochs", lab, 0, 0, ["--epochs", "80"])
        s.peer_net("lab peer tx0 80 epochs", lab, 0, 0, ["--epochs", "80"])
        s.csipos_net("lab csipos tx0 batch128 lr1e-3 all rows", lab, 0, 0,
                     ["--batch", "128", "--lr", "1e-3", "--val-fraction", "0", "--patience", "0"])
        s.csipos_net("lab csipos tx1 batch128 lr1e-3 all rows", lab, 0, 1,
                     ["--batch", "128", "--lr", "1e-3", "--val-fraction", "0", "--patience", "0"])
        c = [s.done_pred("lab csipos tx0 batch128 lr1e-3 all rows"), s.done_pred("lab csipos tx1 batch128 lr1e-3 all rows")]
        for method, extra in METHODS:
            s.csipos_fuse(f"lab csipos 2 TX batch128 lr1e-3 all rows {label(method, extra)}", lab, c, method, extra,
                          t("lab csipos tx0 batch128 lr1e-3 all rows") + t("lab csipos tx1 batch128 lr1e-3 all rows"))
    if "augment" in parts:
        # Lever: augmentation, one network (TX1); the peer has none (its plain row is the reference).
        s.csipos_net("lab csipos tx0 augment noise 30 dB", lab, 0, 0,
                     ["--augment", "--augment-gain-db", "0", "--augment-delay", "0"])
        s.csipos_net("lab csipos tx0 augment gain 1 dB + noise 30 dB + delay 0.5", lab, 0, 0, ["--augment"])
    if "stack" in parts:
        # The levers together: augmentation on both TX networks, then every fusion rule.
        full = "augment gain 1 dB + noise 30 dB + delay 0.5"
        c = [s.csipos_net(f"lab csipos tx{m} {full}", lab, 0, m, ["--augment"]) for m in (0, 1)]
        cost = sum(t(f"lab csipos tx{m} {full}") for m in (0, 1))
        for method, extra in METHODS:
            s.csipos_fuse(f"lab csipos 2 TX augmented {label(method, extra)}", lab, c, method, extra, cost)
    if "multipoint" in parts:
        mp = s.data("livingroom-multipoint", 2)
        c = [s.csipos_net(f"mp csipos ap{b} tx{m}", mp, b, m) for b in (0, 1) for m in (0, 1)]
        cost = sum(t(f"mp csipos ap{b} tx{m}") for b in (0, 1) for m in (0, 1))
        for method, extra in METHODS:
            s.csipos_fuse(f"mp csipos 4 maps {label(method, extra)}", mp, c, method, extra, cost)
        p = [s.peer_net(f"mp peer ap{b} tx{m}", mp, b, m) for b in (0, 1) for m in (0, 1)]
        s.peer_fuse("mp peer 4 maps", p, PEER_METHODS, sum(t(f"mp peer ap{b} tx{m}") for b in (0, 1) for m in (0, 1)))


if __name__ == "__main__":
    main()
