#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# csipos.features from Python beside, in the same run: the C++ kernel it wraps
# (bench_features, Google Benchmark, the same 1,024-packet array shape) and the fair NumPy/SciPy
# peer (bench/peers/features_peer.py, best of 1 and 2 threads). Goals: within 10 % of the kernel,
# >= 5x the peer. Medians of RUNS (default 5). Prints a markdown section.
#   bash bench/run_python_bench.sh [BUILD_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
runs=${RUNS:-5}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
[[ -f $(ls "$build"/python/csipos/_core*.so 2>/dev/null | head -1) ]] || { echo "run_python_bench.sh: no Python module in $build/python (pybind11-dev missing?)" >&2; exit 1; }
export MALLOC_MMAP_THRESHOLD_=268435456 MALLOC_TRIM_THRESHOLD_=536870912
for ((i = 0; i < runs; i++)); do  # interleaved, so a noisy minute hits all three alike
  "$build/bench/bench_features" --benchmark_filter='bm_extract/.*/2/' --benchmark_format=json 2>/dev/null >> "$work/kernel.jsonl"
  PYTHONPATH="$build/python" /usr/bin/python3 "$here/python_features.py" 2 >> "$work/python.jsonl"
  for t in 1 2; do GLIBC_TUNABLES=glibc.malloc.hugetlb=1 /usr/bin/python3 "$here/peers/features_peer.py" --samples 4096 --threads "$t" >> "$work/peer.jsonl"; done
done
/usr/bin/python3 - "$work" "$runs" <<'PY'
import json, re, statistics, sys
work, runs = sys.argv[1], sys.argv[2]
kernel = {}
text = open(f"{work}/kernel.jsonl").read()
for doc in re.findall(r"\{\s*\"context\".*?\n\}\n?", text, re.S):
    for b in json.loads(doc)["benchmarks"]:
        kernel.setdefault(b["name"].split("/")[1], []).append(b["items_per_second"])
py, peer = {}, {}
for line in open(f"{work}/python.jsonl"):
    r = json.loads(line); py.setdefault((r["type"], r["out"]), []).append(r["samples_per_s"])
for line in open(f"{work}/peer.jsonl"):
    r = json.loads(line); peer.setdefault((r["type"], r["threads"]), []).append(r["samples_per_s"])
print(f"## csipos.features from Python (AP-samples/s, 1,024 packets of VHT80 4 x 2 CSI, 2 threads; medians of {runs})\n")
print("| type | csipos.features, out= reused | a fresh array per call | C++ kernel (bench_features) | Python / kernel | fair NumPy peer (best of 1, 2 thr) | speed-up over the peer |")
print("|---|---|---|---|---|---|---|")
for t in ["autocorr_ls", "autocorr_ifft", "autocorr_freq", "beamspace_ls"]:
    p, fresh, k = statistics.median(py[(t, True)]), statistics.median(py[(t, False)]), statistics.median(kernel[t])
    q = max(statistics.median(peer[(t, th)]) for th in (1, 2))
    print(f"| {t} | {p:,.0f} | {fresh:,.0f} | {k:,.0f} | {100 * p / k:.0f} % | {q:,.0f} | {p / q:.1f}x |")
print("\nGoals: within 10 % of the C++ kernel, >= 5x the peer. The three run interleaved, on the same array shape; "
      "the Python figures include the call and the argument checks; the extractor is built once (the module keeps the last 4). "
      "Python / kernel and the speed-up are for out= reused, as a loop over batches uses it; a fresh 16 MB array per call "
      "adds its page faults. The peer writes a fresh array per batch.")
PY
