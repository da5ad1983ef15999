#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""PyTorch peer of the csipos probability-map network: the same six-layer net (BatchNorm after
linear 1 and 2, ReLU, K = 484 softmax outputs, stable BCE), AdamW, the same batch and thread
count. Measures training samples/s, batch-1 inference latency and batch-1024 throughput.
Prints one JSON line.

Batch 1 is measured the way a competent user deploys it, next to the module call: BatchNorm
folded into linear 1 and 2 (W' = s W, b' = s (b - mean) + beta, as csipos's dense form does), the
weights contiguous float32, and each layer one torch.addmv (a matrix-vector product: nn.Linear on
x[:1] is an M = 1 GEMM that repacks the weights on every call) with relu_ in place. Warm: the
same input again and again (weights stay in cache where they fit); cold: a 256 MiB tensor read
before each timed pass, so the weights come from DRAM. Run it with csipos's allocator policy
(the bench script sets MALLOC_MMAP_THRESHOLD_, MALLOC_TRIM_THRESHOLD_, glibc.malloc.hugetlb)."""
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


def folded_layers(net):
    """(weight [out, in], bias, relu) per linear layer, BatchNorm folded in (evaluation mode)."""
    mods = list(net)
    layers = []
    for i, m in enumerate(mods):
        if not isinstance(m, torch.nn.Linear):
            continue
        w, b = m.weight.detach().clone(), m.bias.detach().clone()
        nxt = mods[i + 1] if i + 1 < len(mods) else None
        if isinstance(nxt, torch.nn.BatchNorm1d):
            s = nxt.weight.detach() / torch.sqrt(nxt.running_var + nxt.eps)
            w, b = w * s[:, None], s * (b - nxt.running_mean) + nxt.bias.detach()
        relu = any(isinstance(x, torch.nn.ReLU) for x in mods[i + 1:i + 3])
        layers.append((w.contiguous(), b.contiguous(), relu))
    return layers


def folded_forward(layers, x):
    for w, b, relu in layers:
        x = torch.addmv(b, w, x)
        if relu:
            x.relu_()
    return torch.softmax(x, 0)


def batch1_latencies(layers, x, cold, repeats=300):
    evict = torch.ones(64 << 20) if cold else None  # 256 MiB, as csipos's benchmark
    out = []
    with torch.no_grad():
        for _ in range(20):
            folded_forward(layers, x)
        for i in range(repeats):
            if evict is not None:
                evict.sum()  # reads every line (on the intra-op threads), as csipos's benchmark does
            t0 = time.perf_counter()
            folded_forward(layers, x)
            out.append(time.perf_counter() - t0)
    return sorted(out)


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
    layers = folded_layers(net)
    with torch.no_grad():  # the folded form computes the same maps
        ref = torch.softmax(net(x[:1]), 1)[0]
        assert torch.allclose(folded_forward(layers, x[0]), ref, rtol=1e-3, atol=1e-6)
    warm = batch1_latencies(layers, x[0], cold=False)
    cold = batch1_latencies(layers, x[0], cold=True, repeats=100)
    print(json.dumps({"train_samples_per_s": train_rate,
                      "folded_batch1_warm_us": 1e6 * statistics.median(warm),
                      "folded_batch1_cold_us": 1e6 * statistics.median(cold),
                      "threads": args.threads,
                      "latency_batch1_median_us": 1e6 * statistics.median(latencies),
                      "latency_batch1_p99_us": 1e6 * latencies[int(0.99 * len(latencies))],
                      "infer_batch1024_samples_per_s": batch_rate,
                      "torch": torch.__version__}))


if __name__ == "__main__":
    main()
