#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# One benchmark report: runs the capability benchmarks whose peers have been made fair
# and writes bench/results.md - per capability csipos, the fair peer, the ratio, the limit on this
# machine and the share of it, medians of RUNS (default 5), with the CPU, the date and the commit.
#   bash bench/run_all.sh [BUILD_DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=$(cd "${1:-$here/../build}" && pwd)
export RUNS=${RUNS:-5}
out=$here/results.md
# Written as results.md.partial and renamed when complete, as csipos writes its own files.
tmp=$out.partial
trap 'rm -f "$tmp" "$tmp.err" "$tmp.section"' EXIT
# One section per capability; a section that fails says so in the report (its error's last
# line; the whole error on the terminal) and the others are kept.
section() {
  local title=$1 script=$2
  if bash "$here/$script" "$build" > "$tmp.section" 2> "$tmp.err"; then
    cat "$tmp.section"
    cat "$tmp.err" >&2
  else
    cat "$tmp.err" >&2
    echo "## $title"
    echo
    echo "Not measured: \`$script\` failed: $(tail -n 1 "$tmp.err")"
  fi
  echo
}
cpu=$(lscpu | sed -n 's/^Model name: *//p' | head -1)
{
  echo "# csipos benchmarks"
  echo
  echo "Written by \`bash bench/run_all.sh\` on $(date -u +%Y-%m-%d) at $(git -C "$here/.." describe --always --dirty 2>/dev/null || echo "an unknown commit") (the build in \`$build\`):"
  echo "$cpu, $(nproc) cores, $(free -g | awk '/^Mem:/ {print $2}') GB RAM. Medians of $RUNS runs; speed-ups are csipos's"
  echo "rate / the peer's (or the peer's time / csipos's: > 1 means csipos is faster), measured in the same run. Peers: \`bench/peers/\`, each written as a competent NumPy/SciPy/PyTorch user would"
  echo "(single precision, vectorised, warmed up, the allocator policy csipos uses, the best of 1 and 2 threads)."
  echo
  section "Feature extraction kernels" run_features_bench.sh
  section "Command line" run_cli_bench.sh
  section "Simulator" run_sim_bench.sh
  RUNS=$(( RUNS < 3 ? RUNS : 3 )) section "Probability-map network" run_nn_bench.sh
  section "Deployed chain end to end" run_locate_bench.sh
  RUNS=$(( RUNS < 3 ? RUNS : 3 )) section "A whole training run" run_train_bench.sh
  section "Live fusion service" run_live_bench.sh
  RUNS=$(( RUNS < 3 ? RUNS : 3 )) section "Live latency" run_live_latency.sh
  # The parse runs on a reference capture of ../shared/fixtures (or CSIPOS_FIXTURES_DIR).
  section "Capture parsing" run_parse_bench.sh
  section "csipos.features from Python" run_python_bench.sh
} > "$tmp"
mv "$tmp" "$out"
rm -f "$tmp.err" "$tmp.section"
trap - EXIT
echo "wrote $out"
