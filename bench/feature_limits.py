# SPDX-License-Identifier: MIT
"""The limit of each feature type on this machine (MR = 4, MT = 2, W = 256, C = 64), from the rates
bench_features measured in the same run: each stage's FLOPs at its own measured rate (cgemm on
the LS shape, in-cache FFTW on each FFT's own shape and batch, 5 N log2 N FLOPs per FFT) plus the
bytes moved (16 KB of CSI in, the features out) at the copy rate, all on 2 threads. Used by
run_features_bench.sh and run_cli_bench.sh."""

KERNELS = {"autocorr_ls": 4096, "autocorr_ifft": 4096, "autocorr_freq": 4096, "beamspace_ls": 512}  # reals per sample
RATE_FILTER = "bm_cgemm_rate/2|bm_fft_rate/8/128/2/1|bm_fft_rate/1/256/2/4|bm_fft_rate/1/128/2/8|bm_fft_rate/1/8/2/256|bm_stream_copy/2"


def rates(medians):
    """(cgemm, fft 2-D, fft 1-D) FLOP/s and copy B/s: the best of the repetitions (the "max"
    aggregate bench_features reports for its rate benchmarks; a limit takes the best rate seen)."""
    best = medians.get("max", medians)
    return (best["bm_cgemm_rate/2/real_time"]["GFLOP/s"] * 1e9,
            best["bm_fft_rate/8/128/2/1/real_time"]["GFLOP/s"] * 1e9,
            best["bm_fft_rate/1/256/2/4/real_time"]["GFLOP/s"] * 1e9,
            best["bm_stream_copy/2/real_time"]["GB/s"] * 1e9)


def short_fft_rates(medians):
    """FLOP/s of the autocorrelation's batched 128-point delay rows and of 8-point transforms."""
    best = medians.get("max", medians)
    return (best["bm_fft_rate/1/128/2/8/real_time"]["GFLOP/s"] * 1e9,
            best["bm_fft_rate/1/8/2/256/real_time"]["GFLOP/s"] * 1e9)


def seconds_per_sample(kernel, medians):
    """Seconds per AP-sample at the limit, on 2 threads."""
    gemm, fft2, fft1, copy = rates(medians)
    fft128, fft8 = short_fft_rates(medians)
    ls = 8 * 8 * 64 * 242 / gemm                   # LS delay transform: [8 x 242] x [242 x 64] complex
    # autocorr (features/autocorrelation.h): per packet, 8 (TX, RX) delay rows through a 128-point
    # FFT; per TX antenna the lags 0..MR-1 as products of those rows (10 (RX, RX') products per
    # delay bin, 8 FLOPs each, at the cgemm rate as the vector rate); then the 8 lag rows through
    # a 128-point FFT (the negative lags are the conjugates).
    acf = 2 * 8 * 5 * 128 * 7 / fft128 + 2 * 10 * 128 * 8 / gemm
    ifft = 8 * 5 * 256 * 8 / fft1                  # one 256-point IFFT per antenna pair
    # autocorr-freq: the lags 0..MR-1 only (the negative ones are their conjugates): 10 (RX, RX')
    # products per tone and TX, then MR lag rows per TX through a 256-point IFFT
    lags = 10 * 256 * 2 * 8 / gemm
    lag_ifft = 8 * 5 * 256 * 8 / fft1
    moved = (256 * 8 * 8 + 4 * KERNELS[kernel]) / copy
    return moved + {
        "autocorr_ls": ls + acf,
        "autocorr_ifft": ifft + acf,
        "autocorr_freq": lags + lag_ifft,
        "beamspace_ls": ls + 2 * 64 * 5 * 4 * 2 / fft1,
    }[kernel]


def medians_by_name(benchmark_json):
    """Medians by run name; under "max", the maxima of the benchmarks that report one."""
    out = {b["run_name"]: b for b in benchmark_json["benchmarks"] if b.get("aggregate_name") == "median"}
    out["max"] = {b["run_name"]: b for b in benchmark_json["benchmarks"] if b.get("aggregate_name") == "max"}
    return out


def file_to_file_floor(source, out_bytes, work, runs=5, request=2 << 20):
    """(copy, replace) seconds, medians of `runs`: what moving the bytes of a file-to-file run
    costs this machine's page cache, without any feature work. `copy` reads every byte of `source`
    and writes `out_bytes` to a new file, 2 MB a request on one thread (a CPU's work: both files
    stay in the page cache); `replace` is what csipos's commit pays to put it in place of the
    previous run's output, an unlink of an old file of `out_bytes` written moments before (its
    pages still dirty). A run can do no better than start-up + kernel + copy / 2 + replace on 2
    cores: the copies can share both cores with the kernel, the replace comes after both."""
    import os
    import statistics
    import time
    buf = bytearray(request)
    view = memoryview(buf)
    size = os.path.getsize(source)
    copies, replaces = [], []
    for r in range(runs + 1):
        old, new = f"{work}/floor_old.bin", f"{work}/floor_new.bin"
        t = time.perf_counter()
        src = os.open(source, os.O_RDONLY)
        dst = os.open(new, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        for at in range(0, size, request):
            os.preadv(src, [view], at)
        for at in range(0, out_bytes, request):
            os.pwrite(dst, view[:min(request, out_bytes - at)], at)
        os.close(dst)
        os.close(src)
        copied = time.perf_counter() - t
        t = time.perf_counter()
        if os.path.exists(old):
            os.unlink(old)
        replaced = time.perf_counter() - t
        os.rename(new, old)  # the next round's old output, written moments before
        if r:  # the first round warms the page cache and makes the first old file
            copies.append(copied)
            replaces.append(replaced)
    os.unlink(f"{work}/floor_old.bin")
    return statistics.median(copies), statistics.median(replaces)

