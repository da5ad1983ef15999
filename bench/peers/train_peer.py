#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Accuracy peer of `csipos train`: the straightforward NumPy/PyTorch pipeline the issue measures
on QuaDRiGa channels, run on csipos feature files so both see the same inputs.

Same network (six linear layers, BatchNorm after 1 and 2, ReLU, softmax over a 22 x 22 grid
spanning the dataset's area), bilinear minimum-variance targets, the stable BCE, Adam at a fixed
learning rate 1e-3 (or cosine decay to --lr-floor of it, --schedule cosine), batch 128, a fixed number of epochs, no
validation split. --init glorot gives Glorot-uniform weights as DESIGN §6 asks.
Reads `csipos features` files (`/features`, `/positions`) and the dataset file for the area.
Prints one JSON line: mean / median / p95 test error [m] and the training time [s]."""
import argparse
import json
import time

import h5py
import numpy as np
import torch

from nn_peer import bce, make_net  # the same network and loss as the throughput peer


def bilinear_targets(pos, lo, hi, kx, ky):
    """PMF over the kx * ky grid (x fastest) whose mean is pos, clamped into the area."""
    u = np.clip((pos[:, 0] - lo[0]) / (hi[0] - lo[0]) * (kx - 1), 0, kx - 1)
    v = np.clip((pos[:, 1] - lo[1]) / (hi[1] - lo[1]) * (ky - 1), 0, ky - 1)
    i = np.minimum(np.floor(u).astype(int), kx - 2)
    j = np.minimum(np.floor(v).astype(int), ky - 2)
    fu, fv = u - i, v - j
    p = np.zeros((len(pos), kx * ky), np.float32)
    rows = np.arange(len(pos))
    for di, dj, w in ((0, 0, (1 - fu) * (1 - fv)), (1, 0, fu * (1 - fv)),
                      (0, 1, (1 - fu) * fv), (1, 1, fu * fv)):
        np.add.at(p, (rows, (j + dj) * kx + i + di), w)
    return p


def select_tx(features, tx):
    """[N, F] as is; [N, MT, F] -> TX `tx`'s [N, F] (or the MT vectors concatenated)."""
    if features.ndim == 3:
        features = features[:, tx, :] if tx is not None else features.reshape(len(features), -1)
    return np.ascontiguousarray(features, dtype=np.float32)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--train-features", required=True)
    ap.add_argument("--test-features", required=True)
    ap.add_argument("--dataset", required=True, help="dataset file with area_min_m/area_max_m")
    ap.add_argument("--hidden", type=int, nargs=5, default=[1024, 512, 512, 256, 256])
    ap.add_argument("--grid", type=int, default=22)
    ap.add_argument("--epochs", type=int, default=30)
    ap.add_argument("--batch", type=int, default=128)
    ap.add_argument("--lr", type=float, default=1e-3)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--schedule", choices=["constant", "cosine"], default="constant",
                    help="learning rate: fixed, or cosine decay to 0 over the epochs")
    ap.add_argument("--lr-floor", type=float, default=0.0,
                    help="cosine: decay to this fraction of --lr (csipos train: 0.02)")
    ap.add_argument("--init", choices=["torch", "glorot"], default="torch",
                    help="linear-layer weights: PyTorch's default or Glorot-uniform (zero biases)")
    ap.add_argument("--tx", type=int, default=None,
                    help="per-TX feature files ([N, MT, F], `csipos features --per-tx`): train on TX m")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--bf16", action="store_true",
                    help="training's forward pass under CPU autocast to bfloat16 (as csipos train --precision bf16)")
    ap.add_argument("--time-budget-s", type=float, default=None,
                    help="train for about this long: the epochs the first epoch's pace allows (overrides --epochs after epoch 1)")
    ap.add_argument("--save-maps", default=None,
                    help="write the test maps, grid and true positions to this .npz (for fuse_peer.py)")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    with h5py.File(args.dataset) as d:
        lo, hi = d.attrs["area_min_m"], d.attrs["area_max_m"]
    with h5py.File(args.train_features) as f:
        x_train = torch.from_numpy(select_tx(f["features"][:], args.tx))
        pos_train = f["positions"][:, :2]
    with h5py.File(args.test_features) as f:
        x_test = torch.from_numpy(select_tx(f["features"][:], args.tx))
        pos_test = f["positions"][:, :2]
    k = args.grid
    gx, gy = np.meshgrid(np.linspace(lo[0], hi[0], k), np.linspace(lo[1], hi[1], k))
    grid = torch.from_numpy(np.stack([gx.ravel(), gy.ravel()], 1).astype(np.float32))
    p_train = torch.from_numpy(bilinear_targets(pos_train, lo, hi, k, k))

    net = make_net(x_train.shape[1], args.hidden, k * k)
    if args.init == "glorot":
        for layer in net:
            if isinstance(layer, torch.nn.Linear):
                torch.nn.init.xavier_uniform_(layer.weight)
                torch.nn.init.zeros_(layer.bias)
    opt = torch.optim.Adam(net.parameters(), lr=args.lr)
    steps_per_epoch = len(x_train) // args.batch
    sched = (torch.optim.lr_scheduler.CosineAnnealingLR(opt, args.epochs * steps_per_epoch, eta_min=args.lr_floor * args.lr)
             if args.schedule == "cosine" else None)
    start = time.perf_counter()
    n = len(x_train)
    epochs = args.epochs
    epoch = 0
    while epoch < epochs:
        net.train()
        order = torch.randperm(n)
        for b in range(0, n - args.batch + 1, args.batch):
            idx = order[b:b + args.batch]
            opt.zero_grad()
            with torch.autocast("cpu", dtype=torch.bfloat16, enabled=args.bf16):
                out = net(x_train[idx])
            bce(out.float(), p_train[idx]).backward()
            opt.step()
            if sched is not None:
                sched.step()
        epoch += 1
        if epoch == 1 and args.time_budget_s:
            # As many epochs as the budget holds at the first epoch's pace, the cosine replanned
            # over them (fast-forwarded past the steps taken).
            epochs = max(1, int(args.time_budget_s / (time.perf_counter() - start)))
            if sched is not None:
                sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, epochs * steps_per_epoch, eta_min=args.lr_floor * args.lr)
                for _ in range(steps_per_epoch):
                    sched.step()
    train_s = time.perf_counter() - start
    net.eval()
    with torch.no_grad():
        maps = torch.softmax(net(x_test), 1)
        est = maps @ grid
    if args.save_maps:
        np.savez(args.save_maps, maps=maps.numpy(), grid=grid.numpy(), positions=pos_test, shape=[k, k])
    err = np.linalg.norm(est.numpy() - pos_test, axis=1)
    print(json.dumps({"epochs": epochs, "train_s": train_s, "n": len(err),
                      "mean_m": float(err.mean()), "median_m": float(np.median(err)),
                      "p95_m": float(np.percentile(err, 95))}))


if __name__ == "__main__":
    main()
