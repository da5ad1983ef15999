#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""PyTorch peer of the csipos probability-map network: the same six-layer net (BatchNorm after
linear 1 and 2, ReLU, K = 484 softmax outputs, stable BCE), AdamW, the same batch and thread
count. Measures training samples/s, batch-1 inference latency and batch-1024 throughput.
Prints one JSON line."""
import argparse
import json
import statistics
import time

import torch


def make_net(f, hidden, k):
    h = hidden
    return torch.nn.Sequential(
        torch.nn.Linear(f, h[0]), torch.nn.BatchNorm1d(h[0]), torch.nn.ReLU(),
        torch.nn.Linear(h[0], h[1]), torch.nn.BatchNorm1d(h[1]), torch.nn.ReLU(),
        torch.nn.Linear(h[1], h[2]), torch.nn.ReLU(),
        torch.nn.Linear(h[2], h[3]), torch.nn.ReLU(),
        torch.nn.Linear(h[3], h[4]), torch.nn.ReLU(),
        torch.nn.Linear(h[4], k))


def bce(logits, p):
    log_q = torch.log_softmax(logits, 1)
    log_not_q = torch.log(-torch.expm1(log_q.clamp_max(-1e-12)))
    return -(p * log_q + (1 - p) * log_not_q).mean()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--features", type=int, default=4096)
    ap.add_argument("--outputs", type=int, default=484)
    ap.add_argument("--hidden", type=int, nargs=5, default=[1024, 512, 512, 256, 256])
    ap.add_argument("--batch", type=int, default=128)
    ap.add_argument("--steps", type=int, default=60)
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(1)
    net = make_net(args.features, args.hidden, args.outputs)
    opt = torch.optim.AdamW(net.parameters(), lr=1e-3, weight_decay=0.0)
    x = torch.randn(args.batch * 8, args.features)
    p = torch.softmax(torch.randn(args.batch * 8, args.outputs), 1)
    net.train()
    for step in range(5):  # warm-up
        i = step % 8
        opt.zero_grad()
        bce(net(x[i * args.batch:(i + 1) * args.batch]), p[i * args.batch:(i + 1) * args.batch]).backward()
        opt.step()
    start = time.perf_counter()
    for step in range(args.steps):
        i = step % 8
        opt.zero_grad()
        loss = bce(net(x[i * args.batch:(i + 1) * args.batch]), p[i * args.batch:(i + 1) * args.batch])
        loss.backward()
        opt.step()
        loss.item()
    train_rate = args.steps * args.batch / (time.perf_counter() - start)
    net.eval()
    latencies = []
    with torch.no_grad():
        one = x[:1]
        for _ in range(20):
            torch.softmax(net(one), 1)
        for _ in range(300):
            t0 = time.perf_counter()
            torch.softmax(net(one), 1)
            latencies.append(time.perf_counter() - t0)
        big = torch.randn(1024, args.features)
        torch.softmax(net(big), 1)
        t0 = time.perf_counter()
        for _ in range(5):
            torch.softmax(net(big), 1)
        batch_rate = 5 * 1024 / (time.perf_counter() - t0)
    latencies.sort()
    print(json.dumps({"train_samples_per_s": train_rate,
                      "latency_batch1_median_us": 1e6 * statistics.median(latencies),
                      "latency_batch1_p99_us": 1e6 * latencies[int(0.99 * len(latencies))],
                      "infer_batch1024_samples_per_s": batch_rate,
                      "torch": torch.__version__}))


if __name__ == "__main__":
    main()
