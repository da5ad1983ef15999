#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Capture parsing on the 4366c0 Nexmon fixture (293 frames, VHT80), medians of RUNS runs:
#   - memory vs memory: csipos's importer on the capture's bytes (bench_parse bm_nexmon_4366c0)
#     next to the fair NumPy peer on the same bytes (bench/peers/parse_peer.py);
#   - file vs file: the same with the file opened and read inside each timed pass (page cache);
#   - process start to exit: `csipos import nexmon` writing its dataset file next to the peer's
#     script parsing the capture and writing the CSI and times with h5py;
#   - the limit: the bytes moved (the capture in, complex64 CSI out) at the rate a memcpy of the
#     capture's size reaches on one thread (bench_parse bm_copy_capture_size, same run).
# Then the FeitCSI (AX210) fixtures VHT80 and HE-SU 160, memory to memory, against
# bench/peers/feitcsi_peer.py (checked to give csipos's CSI exactly), with the same limit.
# And the PicoScenes AX200 fixture against bench/peers/picoscenes_peer.py, the same way.
# Both sides get csipos's allocator policy (the peer also its huge-page heap), as in every bench.
# Prints a markdown section (bench/run_all.sh collects it into bench/results.md).
#   bash bench/run_parse_bench.sh [BUILD_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
runs=${RUNS:-5}
pcap=${CSIPOS_FIXTURES_DIR:-$here/../../shared/fixtures}/nexmon/example_4366c0.pcap
[[ -f $pcap ]] || { echo "run_parse_bench.sh: no reference capture at '$pcap' (set CSIPOS_FIXTURES_DIR)" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export MALLOC_MMAP_THRESHOLD_=268435456 MALLOC_TRIM_THRESHOLD_=536870912
peer=(env GLIBC_TUNABLES=glibc.malloc.hugetlb=1 /usr/bin/python3 "$here/peers/parse_peer.py" --pcap "$pcap")
"$build/bench/bench_parse" --benchmark_filter='bm_nexmon|bm_copy|bm_feitcsi|bm_picoscenes' --benchmark_repetitions="$runs" \
  --benchmark_report_aggregates_only=true --benchmark_format=json > "$work/c.json" 2> "$work/c.err" \
  || { cat "$work/c.err" >&2; exit 1; }
# The peer must produce csipos's CSI before it is timed.
"$build/apps/csipos/csipos" import nexmon --capture "$pcap" --chip 4366c0 --position 0 0 --out "$work/ref.h5" > "$work/import.log" 2>&1 \
  || { cat "$work/import.log" >&2; exit 1; }
"${peer[@]}" --check "$work/ref.h5"
for ((i = 0; i < runs; i++)); do "${peer[@]}" >> "$work/p.jsonl"; done
feit=$(dirname "$pcap")/../feitcsi
feit_peer=(env GLIBC_TUNABLES=glibc.malloc.hugetlb=1 /usr/bin/python3 "$here/peers/feitcsi_peer.py")
for f in VHT80_5500 HESU160_5500; do
  "$build/apps/csipos/csipos" import feitcsi --capture "$feit/$f.csi" --position 0 0 --out "$work/$f.h5" >> "$work/import.log" 2>&1 \
    || { cat "$work/import.log" >&2; exit 1; }
  "${feit_peer[@]}" --file "$feit/$f.csi" --check "$work/$f.h5" > /dev/null
  for ((i = 0; i < runs; i++)); do "${feit_peer[@]}" --file "$feit/$f.csi" >> "$work/feit-$f.jsonl"; done
done
pico=$(dirname "$pcap")/../picoscenes/picoscenes_ax200_example.csi
pico_peer=(env GLIBC_TUNABLES=glibc.malloc.hugetlb=1 /usr/bin/python3 "$here/peers/picoscenes_peer.py" --file "$pico")
"$build/apps/csipos/csipos" import picoscenes --capture "$pico" --position 0 0 --out "$work/pico.h5" >> "$work/import.log" 2>&1 \
  || { cat "$work/import.log" >&2; exit 1; }
"${pico_peer[@]}" --check "$work/pico.h5" > /dev/null
for ((i = 0; i < runs; i++)); do "${pico_peer[@]}" >> "$work/pico.jsonl"; done

/usr/bin/python3 - "$work" "$build/apps/csipos/csipos" "$pcap" "$runs" "${peer[@]}" <<'PY'
import json, os, statistics, subprocess, sys, time
work, csipos, pcap, runs, peer = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4]), sys.argv[5:]
med = {b["run_name"]: b for b in json.load(open(f"{work}/c.json"))["benchmarks"] if b.get("aggregate_name") == "median"}
rate = lambda name: med[name + "/real_time"]["items_per_second"]
p = [json.loads(l) for l in open(f"{work}/p.jsonl")]
pm = statistics.median(r["memory_packets_per_s"] for r in p)
pf = statistics.median(r["file_packets_per_s"] for r in p)
cm, cf = rate("bm_nexmon_4366c0"), rate("bm_nexmon_4366c0_file")
import h5py
with h5py.File(f"{work}/ref.h5") as f:
    rows, w, mr, mt = f["ap/0/csi"].shape
frames = rows * mr * mt                                       # one frame per row and (core, stream)
moved = os.path.getsize(pcap) + rows * w * mr * mt * 8        # the capture in, complex64 CSI out
copy = med["bm_copy_capture_size/real_time"]["bytes_per_second"]
limit = frames * copy / moved                                # frames/s at the copy rate

def wall(cmd):
    t = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t

def median_wall(cmd):
    wall(cmd)  # warm the page cache
    return statistics.median(wall(cmd) for _ in range(runs))

out = f"{work}/c.h5"
ci = median_wall([csipos, "import", "nexmon", "--capture", pcap, "--chip", "4366c0", "--position", "0", "0", "--out", out])
pi = median_wall(peer + ["--write", f"{work}/p.h5"])
print(f"## Capture parsing, Nexmon 4366c0 fixture ({frames} frames, W = {w}; medians of {runs})\n")
print("| pair | csipos | fair peer | csipos speed-up | limit | csipos / limit |\n|---|---|---|---|---|---|")
print(f"| memory to memory, frames/s (1 thr) | {cm:,.0f} | {pm:,.0f} | {cm / pm:.1f}x | {limit:,.0f} | {100 * cm / limit:.0f} % |")
print(f"| file to memory (page cache), frames/s | {cf:,.0f} | {pf:,.0f} | {cf / pf:.1f}x | | |")
print(f"| process start to exit, writing HDF5, ms | {1000 * ci:.1f} | {1000 * pi:.1f} | {pi / ci:.1f}x | | |")
print(f"\nThe limit: the capture's {os.path.getsize(pcap) / 1e3:.0f} kB in and the complex64 CSI's {rows * w * mr * mt * 8 / 1e3:.0f} kB out at the "
      f"rate of a memcpy of the capture's size on one thread ({copy / 1e9:.1f} GB/s read + write, bench_parse, same run). "
      "The peer (bench/peers/parse_peer.py) loops in Python only over the record headers and decodes, fftshifts "
      "and groups the whole capture vectorised, and is checked to give csipos's CSI exactly; it keeps no drop report. "
      "The parse is decode-bound, not bandwidth-bound: the copy rate is an upper bound no decoder reaches. Process start to exit includes the interpreter and NumPy/h5py imports, as a user pays them; "
      "csipos writes its full dataset file (positions, metadata), the peer the CSI and times.")

print(f"\n## Capture parsing, FeitCSI (AX210) and PicoScenes (AX200) fixtures, memory to memory (frames/s, 1 thread; medians of {runs})\n")
print("| capture | csipos | fair peer | csipos speed-up | limit | csipos / limit |\n|---|---|---|---|---|---|")
for name, label, peer_file in [("bm_feitcsi/vht80", "FeitCSI VHT80_5500", "feit-VHT80_5500"),
                               ("bm_feitcsi/he160", "FeitCSI HESU160_5500", "feit-HESU160_5500"),
                               ("bm_picoscenes", "PicoScenes AX200 (885 frames, 52 and 56 tones)", "pico")]:
    b = med[f"{name}/real_time"]
    c = b["items_per_second"]
    frames_per_pass = c * b["real_time"] * 1e-6  # real_time in us per pass
    moved = b["file_bytes"] + b["csi_bytes"]
    lim = frames_per_pass * copy / moved
    pr = statistics.median(json.loads(l)["frames_per_s"] for l in open(f"{work}/{peer_file}.jsonl"))
    print(f"| {label} | {c:,.0f} | {pr:,.0f} | {c / pr:.1f}x | {lim:,.0f} | {100 * c / lim:.0f} % |")
print("\nThe peers (bench/peers/feitcsi_peer.py, picoscenes_peer.py) loop in Python over the record headers (PicoScenes: the frames and their segments) only and gather, drop the pilots and "
      "scatter every record of a shape at once; each is checked to give csipos's CSI exactly. The limit: the file in and the "
      "complex64 grid out (zero tones included) at the same memcpy rate.")
PY
