#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Fuzzes every capture parser and the live report decoder with libFuzzer (clang, ASan + UBSan) for SECONDS each (default
# 60), starting from the real captures in CSIPOS_FIXTURES_DIR (default ../shared/fixtures; without
# them, from minimal constructed seeds, said so). Any crash, leak, UB report or
# allocation above 256 MB fails the run; the reproducer is left in build-fuzz/artifacts/.
#   bash scripts/fuzz.sh [SECONDS]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-60}
build=$root/build-fuzz
log=$build/configure-and-build.log
mkdir -p "$build"
export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$root} CCACHE_NOHASHDIR=${CCACHE_NOHASHDIR:-1}  # as scripts/build.sh
fixtures=${CSIPOS_FIXTURES_DIR:-$root/../shared/fixtures}
command -v clang++ >/dev/null || { echo "fuzz.sh: clang++ not found (apt-get install clang)" >&2; exit 1; }
CC=clang CXX=clang++ cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1" "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O1 -g1" \
  "-DCSIPOS_SANITIZE=address;undefined;fuzzer-no-link" -DCSIPOS_WITH_TORCH=OFF -DCSIPOS_BUILD_TESTS=OFF \
  -DCSIPOS_BUILD_BENCH=OFF -DCSIPOS_BUILD_APPS=OFF -DCSIPOS_BUILD_FUZZERS=ON > "$log" 2>&1 \
  || { cat "$log" >&2; exit 1; }
cmake --build "$build" --target nexmon_fuzz intel5300_fuzz esp32_fuzz feitcsi_fuzz picoscenes_fuzz report_fuzz >> "$log" 2>&1 || { tail -30 "$log" >&2; exit 1; }
mkdir -p "$build/artifacts"
run() {  # name, seed files...
  local name=$1; shift
  local corpus=$build/corpus/$name
  mkdir -p "$corpus"
  for seed in "$@"; do cp -f "$seed" "$corpus/"; done
  echo "== fuzzing $name for $seconds s"
  ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    "$build/tests/fuzz/${name}_fuzz" -max_total_time="$seconds" -rss_limit_mb=2048 -malloc_limit_mb=256 \
    -max_len="${MAX_LEN:-65536}" -print_final_stats=1 -artifact_prefix="$build/artifacts/$name-" "$corpus" 2>&1 \
    | grep -E "^(#[0-9]+ *DONE|INFO: Running|stat::number_of_executed_units|==[0-9]+==ERROR|SUMMARY|.*deadly signal)" || true
  [[ ${PIPESTATUS[0]} -eq 0 ]] || { echo "fuzz.sh: $name failed; reproducer in $build/artifacts/" >&2; exit 1; }
}
# The Nexmon target reads a chip byte first: seed with each fixture behind its chip's byte.
seeds=$build/seeds
mkdir -p "$seeds"
if [[ -d $fixtures ]]; then
  { printf '\x03'; cat "$fixtures/nexmon/example_4366c0.pcap"; } > "$seeds/4366c0"
  { printf '\x09'; cat "$fixtures/nexmon/example_43455c0.pcap"; } > "$seeds/43455c0"
  { printf '\x02'; cat "$fixtures/nexmon/example_4358.pcap"; } > "$seeds/4358"
  cp -f "$fixtures/intel5300/example.dat" "$seeds/intel5300.dat"
else
  echo "fuzz.sh: no reference captures at '$fixtures'; seeding with minimal constructed files"
  # A little-endian pcap header (Ethernet) behind each chip byte; one empty 1 x 1 bfee record.
  pcap='\xd4\xc3\xb2\xa1\x02\x00\x04\x00\x00\x00\x00\x00\x00\x00\x00\x00\xff\xff\x00\x00\x01\x00\x00\x00'
  for chip in 4366c0:03 43455c0:09 4358:02; do printf "\\x${chip#*:}$pcap" > "$seeds/${chip%:*}"; done
  { printf '\x00\x85\xbb'; head -c 20 /dev/zero | tr '\0' '\1'; head -c 112 /dev/zero; } > "$seeds/intel5300.dat"
fi
run nexmon "$seeds/4366c0" "$seeds/43455c0" "$seeds/4358"
run intel5300 "$seeds/intel5300.dat"
printf 'CSI_DATA,STA,aa:bb:cc:dd:ee:ff,-43,11,1,0,0,1,0,0,0,0,0,-93,0,6,0,1000,0,100,0,0,0,4,[1 2 3 4]\n' > "$seeds/esp32.csv"
run esp32 "$seeds/esp32.csv"
# FeitCSI: a shape byte (7: any), then the first two records of a fixture, or a constructed one.
if [[ -d $fixtures/feitcsi ]]; then
  for f in HT20_2452 VHT80_5500 HESU40_5500; do
    { printf '\x07'; head -c $(( 2 * (272 + $(od -An -tu4 -N4 "$fixtures/feitcsi/$f.csi" | tr -d ' ')) )) "$fixtures/feitcsi/$f.csi"; } > "$seeds/$f"
  done
  feit_seeds=("$seeds/HT20_2452" "$seeds/VHT80_5500" "$seeds/HESU40_5500")
else
  # One HT20 record: 448 bytes of CSI, 2 x 1 antennas, 56 tones, rate flags HT 20 MHz.
  /usr/bin/python3 -c "
import struct, sys
h = bytearray(272); struct.pack_into('<I', h, 0, 448); h[46], h[47] = 2, 1
struct.pack_into('<I', h, 52, 56); struct.pack_into('<I', h, 92, 2 << 8)
sys.stdout.buffer.write(b'\x07' + bytes(h) + bytes(range(256)) * 2)" | head -c $((1 + 272 + 448)) > "$seeds/feitcsi"
  feit_seeds=("$seeds/feitcsi")
fi
MAX_LEN=131072 run feitcsi "${feit_seeds[@]}"
# PicoScenes: a shape byte (0: any), then the first frames of each fixture (AX200 HT and legacy,
# Intel 5300), or one constructed AX210 HT20 frame of RxSBasic, MVMExtra and CSI v4 segments.
/usr/bin/python3 - "$fixtures/picoscenes" "$seeds" <<'PY'
import os, struct, sys
src, out = sys.argv[1], sys.argv[2]
def frames(path, wanted):
    b = open(path, "rb").read(); pos, got = 0, []
    while pos + 4 <= len(b) and len(got) < wanted:
        n = struct.unpack_from("<I", b, pos)[0] + 4; got.append(b[pos:pos + n]); pos += n
    return got
if os.path.isdir(src):
    ax = frames(f"{src}/picoscenes_ax200_example.csi", 120)
    open(f"{out}/ax200", "wb").write(b"\x00" + b"".join(ax[:2] + ax[116:117]))
    open(f"{out}/iwl5300", "wb").write(b"\x00" + b"".join(frames(f"{src}/picoscenes_iwl5300_example.csi", 5)))
else:
    def seg(name, version, payload):
        n = name.encode() + b"\0"
        return struct.pack("<IB", 1 + len(n) + 2 + len(payload), len(n)) + n + struct.pack("<H", version) + payload
    basic = struct.pack("<HQHHHBHHBBBBBBbbbbb", 0x2100, 0, 5180, 5180, 20, 1, 20, 800, 4, 1, 0, 2, 1, 0, -90, -40, -41, -42, -128)
    mvm = struct.pack("<H", 272) + bytes(272)
    data = bytes(range(224)) * 2
    csi = struct.pack("<HBbHQQIHBBBHBhI", 0x2100, 67, 1, 20, 5180000000, 20000000, 312500, 56, 1, 2, 0, 1, 0, 0, len(data)) + data
    body = struct.pack("<IHB", 0x20150315, 1, 3) + seg("RxSBasic", 3, basic) + seg("MVMExtra", 1, mvm) + seg("CSI", 4, csi) + bytes(28)
    open(f"{out}/ax200", "wb").write(b"\x00" + struct.pack("<I", len(body)) + body)
    open(f"{out}/iwl5300", "wb").write(b"\x00" + struct.pack("<I", len(body)) + body)
PY
MAX_LEN=131072 run picoscenes "$seeds/ax200" "$seeds/iwl5300"
# Valid reports with and without maps, and one of version 1, written by the documented format's
# Python encoder.
PYTHONPATH="$root/tests/integration" /usr/bin/python3 - "$seeds" <<'PY'
import sys
from live_reports import encode_report
s = sys.argv[1]
est = [(0, [1.5, -2.0], [[0.04, 0.01], [0.01, 0.09]]), (1, [1.0, 2.0], [[0.02, 0.0], [0.0, 0.02]])]
open(f"{s}/report", "wb").write(encode_report("lab", "AP1", "02:00:00:00:00:01", 1.0e9, 7, 42, est))
open(f"{s}/report-maps", "wb").write(encode_report("lab", "AP1", "dev", 1.0e9, 8, 42, est, maps=[[0.25] * 4, [0.5, 0.5, 0, 0]],
                                                   grid_id=0x0123456789abcdef))
open(f"{s}/report-v1", "wb").write(encode_report("lab", "AP1", "dev", 1.0e9, 9, 42, est, version=1))
PY
run report "$seeds/report" "$seeds/report-maps" "$seeds/report-v1"
echo "fuzz.sh: no crash in 6 targets x $seconds s"
