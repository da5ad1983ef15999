#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Error per second of training: the figure of merit that chooses the recipe (docs/accuracy.md,
"Error per second").

Each lever that trades accuracy for compute - campaign rows, epochs, widths, features, batch and
learning rate, smaller networks on more rows - is one `csipos train` (timed process start to
exit) -> `predict` -> `evaluate` on the same test rows, beside the plain PyTorch peer
(bench/peers/train_peer.py) trained on the same rows' features for the same wall-clock seconds
(its epochs set by its first epoch's pace, --time-budget-s; its features are csipos's, read from
a file, so the peer's budget buys only training - in its favour). Shorter campaigns are prefixes
of one long simulated walk (the first N rows: a shorter survey of the same room), so every row
of a table is tested on the same rows. The simulation and feature extraction of each campaign
size are timed too: the main job pays them.

Rooms: lab-los (one network, AP1 TX1) and livingroom-multipoint (four networks, one per AP and
TX, fused by Gaussian conflation: the paper's method on the offset-invariant features).
Results append to OUT/results.jsonl; a run already there is not repeated, so a study resumes.
One training at a time: run it on an otherwise idle machine.

  /usr/bin/python3 bench/error_per_second.py --csipos build/apps/csipos/csipos --out /tmp/eps [--only lab mp] [--max-rows 32000]
  ... --out /tmp/eps64 --only budget --max-rows 64000          # a main job's budget: rows, widths, epochs (bf16)
  ... --out /tmp/epsmp --only mp-campaign --max-rows 256000    # the main job's recipe against campaign length
  /usr/bin/python3 bench/error_per_second.py --out /tmp/eps --table      # the Markdown tables
"""
import argparse
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from accuracy import PY, study  # noqa: E402  (the resumable runner of the levers study)

HALF = ["512", "256", "256", "128", "128"]
QUARTER = ["256", "128", "128", "64", "64"]
F32 = ["--precision", "f32"]  # the first study's rows ran before bf16 products existed
FEATURE_FLAGS = {  # csipos train flags -> csipos features flags of the same values
    "offset-invariant, compact": (["--features", "autocorr-freq", "--compact", *F32], ["--type", "autocorr-freq", "--compact"]),
    "offset-invariant, full": (["--features", "autocorr-freq", "--full-features", *F32], ["--type", "autocorr-freq"]),
    "paper's (LS autocorrelation)": (["--features", "autocorr", "--full-features", *F32], ["--type", "autocorr"]),
}
BF16 = ["--features", "autocorr-freq", "--compact", "--precision", "bf16"]


class per_second(study):
    def prefix(self, scenario, rows, max_rows, test_rows):
        """DIR with train.h5 = the first `rows` rows of one max_rows walk, and its test.h5."""
        base = os.path.join(self.out, f"{scenario}-{max_rows}")
        if not os.path.exists(os.path.join(base, "test.h5")):
            self.run([self.csipos, "simulate", "--scenario", scenario, "--out", base, "--train", str(max_rows), "--test",
                      str(test_rows)], f"{scenario}-simulate.log")
        d = os.path.join(self.out, f"{scenario}-{rows}")
        if not os.path.exists(os.path.join(d, "train.h5")):
            os.makedirs(d, exist_ok=True)
            python_dir = os.path.join(os.path.dirname(self.csipos), "..", "..", "python")  # the build's package
            self.run([PY, "-c", "import sys; sys.path.insert(0, sys.argv[4]); import csipos; ds = csipos.Dataset(sys.argv[1]); "
                      "csipos.write_dataset(sys.argv[2], ds.header, ds.read(0, int(sys.argv[3])))",
                      os.path.join(base, "train.h5"), os.path.join(d, "train.h5"), str(rows), python_dir], f"{scenario}-prefix.log")
            os.symlink(os.path.join(base, "test.h5"), os.path.join(d, "test.h5"))
        return d

    def campaign_cost(self, scenario, rows, test_rows):
        """Seconds to simulate a campaign of `rows` and to extract one AP's features from it."""
        name = f"{scenario} simulate {rows} rows"
        if name in self.done:
            return
        d = os.path.join(self.out, f"cost-{scenario}-{rows}")
        _, sim_s = self.run([self.csipos, "simulate", "--scenario", scenario, "--out", d, "--train", str(rows), "--test",
                             str(test_rows)], "cost.log")
        _, feat_s = self.run([self.csipos, "features", "--in", os.path.join(d, "train.h5"), "--out",
                              os.path.join(d, "f.h5"), "--ap", "0", "--per-tx", "--compact", "--type", "autocorr-freq"],
                             "cost.log")
        self.record({"name": name, "who": "csipos", "rows": rows, "simulate_s": sim_s, "features_s": feat_s,
                     "mean_m": float("nan"), "median_m": float("nan"), "p95_m": float("nan")})
        subprocess.run(["rm", "-rf", d], check=True)

    def features_of(self, d, ap, flags):
        """The peer's inputs: `csipos features --per-tx` of train and test with `flags`."""
        key = "-".join(f.lstrip("-") for f in flags)
        out = []
        for split in ("train", "test"):
            f = os.path.join(d, f"{split}-ap{ap}-{key}.feat.h5")
            if not os.path.exists(f):
                self.run([self.csipos, "features", "--in", os.path.join(d, f"{split}.h5"), "--out", f, "--ap", str(ap),
                          "--per-tx", *flags], "features.log")
            out.append(f)
        return out

    def pair(self, prefix, d, ap, tx, train_flags, feature_flags, peer_flags=()):
        """csipos and the peer at csipos's seconds; returns both prediction/map files."""
        pred = self.csipos_net(f"{prefix} csipos", d, ap, tx, train_flags)
        budget = self.done[f"{prefix} csipos"]["train_s"]
        train_f, test_f = self.features_of(d, ap, feature_flags)
        name = f"{prefix} peer"
        maps = os.path.join(self.out, f"{name}.npz")
        if name not in self.done or not os.path.exists(maps):
            out, _ = self.run([PY, os.path.join(HERE, "peers", "train_peer.py"), "--train-features", train_f,
                               "--test-features", test_f, "--dataset", os.path.join(d, "train.h5"), "--tx", str(tx),
                               "--schedule", "cosine", "--lr-floor", "0.02", "--init", "glorot", "--threads",
                               str(self.threads), "--time-budget-s", str(budget), "--save-maps", maps, *peer_flags],
                              f"{name}.log".replace(" ", "_"))
            r = json.loads(out.strip().splitlines()[-1])
            self.record({"name": name, "who": "peer", "epochs": r["epochs"], "budget_s": budget,
                         **{k: r[k] for k in ("mean_m", "median_m", "p95_m", "train_s")}})
        return pred, maps


def lab(s, max_rows, test_rows):
    """One network (AP1 TX1) of lab-los: every lever."""
    compact = FEATURE_FLAGS["offset-invariant, compact"]
    for rows in sorted({4000, 8000, 16000, max_rows}):
        if rows > max_rows:
            continue
        s.campaign_cost("lab-los", rows, test_rows)
        d = s.prefix("lab-los", rows, max_rows, test_rows)
        s.pair(f"lab rows {rows}", d, 0, 0, compact[0], compact[1])
        if rows >= min(16000, max_rows):  # smaller networks on more rows
            s.pair(f"lab rows {rows} half widths", d, 0, 0, [*compact[0], "--hidden", *HALF], compact[1], ["--hidden", *HALF])
    d = s.prefix("lab-los", min(16000, max_rows), max_rows, test_rows)  # the levers below at the default campaign
    for epochs in (10, 20, 60):
        s.pair(f"lab epochs {epochs}", d, 0, 0, [*compact[0], "--epochs", str(epochs)], compact[1])
    s.pair("lab quarter widths", d, 0, 0, [*compact[0], "--hidden", *QUARTER], compact[1], ["--hidden", *QUARTER])
    for batch, lr in ((256, "2e-3"), (512, "4e-3"), (64, "5e-4")):
        s.pair(f"lab batch {batch} lr {lr}", d, 0, 0, [*compact[0], "--batch", str(batch), "--lr", lr], compact[1],
               ["--batch", str(batch), "--lr", lr])
    for label, (train_flags, feature_flags) in FEATURE_FLAGS.items():
        if label != "offset-invariant, compact":
            s.pair(f"lab features {label}", d, 0, 0, train_flags, feature_flags)


def budget(s, max_rows, test_rows):
    """One network of lab-los at a main job's budget (about 40 s), bf16 products for both
    pipelines: how to spend it - rows, widths or epochs. The campaigns are prefixes of one
    max_rows walk (64,000 by default); the test rows do not depend on the campaign's length, so
    these rows compare with the lab table's too."""
    compact = FEATURE_FLAGS["offset-invariant, compact"]
    peer_bf16 = ["--bf16"]
    for rows, widths, epochs in ((16000, None, 30), (32000, HALF, 30), (48000, HALF, 20), (64000, HALF, 15),
                                 (64000, QUARTER, 30), (24000, None, 20)):
        if rows > max_rows:
            continue
        d = s.prefix("lab-los", rows, max_rows, test_rows)
        label = f"budget {rows} rows, {'paper' if widths is None else ('half' if widths == HALF else 'quarter')} widths, {epochs} epochs"
        shape = [] if widths is None else ["--hidden", *widths]
        s.pair(label, d, 0, 0, [*BF16, *shape, "--epochs", str(epochs)], compact[1], [*peer_bf16, *shape])


MAIN_JOB = ["--precision", "bf16", "--hidden", *HALF, "--epochs", "15"]  # scripts/demo.sh's recipe (the budget rows)
CAMPAIGN_FEATURES = {  # the paper's features and the offset-invariant ones, both compact, as the main job uses them
    "paper's features": (["--features", "autocorr", "--compact"], ["--type", "autocorr", "--compact"]),
    "offset-invariant": (["--features", "autocorr-freq", "--compact"], ["--type", "autocorr-freq", "--compact"]),
}


def mp_campaign(s, max_rows, test_rows):
    """The main job's two-AP suite against campaign length, on its recipe: four networks per
    feature kind, fused by Gaussian conflation (the paper's method) and tempered conflation.
    Campaigns beyond 128,000 rows (--max-rows 256000) run the paper's features only."""
    for rows in sorted({32000, 64000, 128000, max_rows}):
        if rows > max_rows:
            continue
        d = s.prefix("livingroom-multipoint", rows, max_rows, test_rows)
        for label, (train_flags, feature_flags) in CAMPAIGN_FEATURES.items():
            if rows > 128000 and label != "paper's features":
                continue  # the offset-invariant features are past the paper's figure by 64,000 rows
            prefix = f"mp campaign {rows} rows, {label}"
            preds, maps, cost, peer_cost = [], [], 0.0, 0.0
            for b in (0, 1):
                for t in (0, 1):
                    p, m = s.pair(f"{prefix} ap{b} tx{t}", d, b, t, [*train_flags, *MAIN_JOB], feature_flags,
                                  ["--bf16", "--hidden", *HALF])
                    preds.append(p)
                    maps.append(m)
                    cost += s.done[f"{prefix} ap{b} tx{t} csipos"]["train_s"]
                    peer_cost += s.done[f"{prefix} ap{b} tx{t} peer"]["train_s"]
            s.csipos_fuse(f"{prefix} 4 NN gauss csipos", d, preds, "gauss", [], cost)
            s.csipos_fuse(f"{prefix} 4 NN prob-t2 csipos", d, preds, "prob", ["--temperature", "2"], cost)
            s.peer_fuse(f"{prefix} 4 NN peer", maps, ["gauss", "prob-t2"], peer_cost)


def mp(s, max_rows, test_rows):
    """Four networks of the two-AP room, fused by Gaussian conflation, against campaign rows."""
    compact = FEATURE_FLAGS["offset-invariant, compact"]
    for rows in sorted({8000, 16000, max_rows}):
        if rows > max_rows:
            continue
        s.campaign_cost("livingroom-multipoint", rows, test_rows)
        d = s.prefix("livingroom-multipoint", rows, max_rows, test_rows)
        preds, maps, cost, peer_cost = [], [], 0.0, 0.0
        for b in (0, 1):
            for t in (0, 1):
                p, m = s.pair(f"mp rows {rows} ap{b} tx{t}", d, b, t, compact[0], compact[1])
                preds.append(p)
                maps.append(m)
                cost += s.done[f"mp rows {rows} ap{b} tx{t} csipos"]["train_s"]
                peer_cost += s.done[f"mp rows {rows} ap{b} tx{t} peer"]["train_s"]
        s.csipos_fuse(f"mp rows {rows} 4 NN gauss csipos", d, preds, "gauss", [], cost)
        s.peer_fuse(f"mp rows {rows} 4 NN peer", maps, ["gauss"], peer_cost)  # recorded as "... 4 NN peer gauss"


def table(out):
    rows = [json.loads(line) for line in open(os.path.join(out, "results.jsonl"))]
    done = {r["name"]: r for r in rows}
    cm = lambda r: f"{100 * r['mean_m']:.2f} / {100 * r['median_m']:.2f} / {100 * r['p95_m']:.2f}"
    print("| lever | csipos: train [s] | csipos [cm] | peer at csipos's seconds: epochs | peer [cm] |")
    print("|---|---:|---|---:|---|")
    for r in rows:
        if r["who"] != "csipos" or not r["name"].endswith(" csipos") or "simulate" in r["name"]:
            continue
        lever = r["name"][: -len(" csipos")]
        peer = done.get(f"{lever} peer") or done.get(lever.replace(" 4 NN gauss", " 4 NN peer gauss"))
        print(f"| {lever} | {r['train_s']:.0f} | {cm(r)} | {peer.get('epochs', '') if peer else ''} | {cm(peer) if peer else ''} |")
    print("\n| campaign | simulate [s] | one AP's features [s] |\n|---|---:|---:|")
    for r in rows:
        if "simulate_s" in r:
            print(f"| {r['name'].replace(' simulate', '')} | {r['simulate_s']:.0f} | {r['features_s']:.0f} |")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--csipos", default=os.path.join(HERE, "..", "build", "apps", "csipos", "csipos"))
    ap.add_argument("--out", required=True)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--only", nargs="*", default=["lab", "mp"], choices=["lab", "mp", "budget", "mp-campaign"])
    ap.add_argument("--max-rows", type=int, default=32000, help="the longest campaign (the others are its prefixes)")
    ap.add_argument("--test-rows", type=int, default=4000)
    ap.add_argument("--table", action="store_true", help="print the Markdown tables of OUT/results.jsonl and exit")
    args = ap.parse_args()
    if args.table:
        return table(args.out)
    s = per_second(os.path.abspath(args.csipos), args.out, args.threads)
    start = time.perf_counter()
    if "lab" in args.only:
        lab(s, args.max_rows, args.test_rows)
    if "mp" in args.only:
        mp(s, args.max_rows, args.test_rows)
    if "budget" in args.only:
        budget(s, args.max_rows, args.test_rows)
    if "mp-campaign" in args.only:
        mp_campaign(s, args.max_rows, args.test_rows)
    print(f"error_per_second.py: {time.perf_counter() - start:.0f} s", file=sys.stderr)


if __name__ == "__main__":
    main()
