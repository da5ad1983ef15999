#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The AP agent's start-up as a user meets it: `csipos agent` with two paper-sized networks (one
# per TX antenna: hidden 1024-512-512-256-256, K = 484) from process start until it says
# "listening on UDP" (checkpoints read, networks folded, broker connected), then its resident
# memory and the libraries it maps, read from /proc while it listens. Medians of RUNS (default
# 9). Two builds side by side in one run when OTHER_BUILD is given (e.g. a checkout of an
# earlier commit): each trains its own checkpoints, in its own format.
#   bash bench/run_agent_startup.sh [BUILD_DIR]      OTHER_BUILD=DIR RUNS=N
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../build}
runs=${RUNS:-9}
command -v mosquitto >/dev/null || { echo "run_agent_startup.sh: mosquitto is not installed (scripts/setup.sh installs it)" >&2; exit 1; }
work=$(mktemp -d)
broker=
cleanup() { [[ -n $broker ]] && kill "$broker" 2>/dev/null; wait 2>/dev/null || true; rm -rf "$work"; }
trap cleanup EXIT
source "$here/../tests/integration/mosquitto_support.sh"
start_mosquitto "$work" "allow_anonymous true"
builds=("$build")
[[ -n ${OTHER_BUILD:-} ]] && builds+=("$OTHER_BUILD")
csipos=$build/apps/csipos/csipos
"$csipos" simulate --scenario livingroom-multipoint --train 600 --test 10 --out "$work/data" >/dev/null
for b in "${!builds[@]}"; do
  for tx in 0 1; do
    "${builds[$b]}/apps/csipos/csipos" train --train "$work/data/train.h5" --out "$work/b$b-tx$tx.ckpt" --ap 0 --tx "$tx" \
      --features autocorr --epochs 1 --quiet >/dev/null
  done
done
/usr/bin/python3 - "$work" "$port" "$runs" "${builds[@]}" <<'PY'
import os, signal, socket, statistics, subprocess, sys, time
work, port, runs, builds = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4:]
def free_port():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(("127.0.0.1", 0)); p = s.getsockname()[1]; s.close(); return p
def one(b, build):
    cmd = [f"{build}/apps/csipos/csipos", "agent", "--site", "lab", "--ap", "AP1", "--model", f"{work}/b{b}-tx0.ckpt",
           "--model", f"{work}/b{b}-tx1.ckpt", "--listen", f"127.0.0.1:{free_port()}", "--port", port, "--threads", "1"]
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    for line in p.stderr:
        if "listening on UDP" in line:
            break
    else:
        sys.exit(f"agent of {build} did not start: {p.wait()}")
    ready = time.perf_counter() - t0
    rss = int(next(l.split()[1] for l in open(f"/proc/{p.pid}/status") if l.startswith("VmRSS:")))
    libs = {l.split()[-1] for l in open(f"/proc/{p.pid}/maps") if ".so" in l.split()[-1]}
    torch = any("libtorch" in l or "libc10" in l for l in libs)
    p.send_signal(signal.SIGTERM); p.wait()
    return ready, rss, len(libs), torch
print("| build | agent start to listening [ms], median | min | resident memory [MiB] | libraries mapped | LibTorch mapped |")
print("|---|---|---|---|---|---|")
results = {b: [] for b in range(len(builds))}
for _ in range(runs):  # interleaved, so both builds see the same machine
    for b, build in enumerate(builds):
        results[b].append(one(b, build))
for b, build in enumerate(builds):
    r = results[b]
    print(f"| {build} | {1e3 * statistics.median(x[0] for x in r):.1f} | {1e3 * min(x[0] for x in r):.1f} | "
          f"{statistics.median(x[1] for x in r) / 1024:.0f} | {r[0][2]} | {'yes' if r[0][3] else 'no'} |")
PY
