#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# One benchmark report: runs the capability benchmarks whose peers have been made fair (issue 14)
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
trap 'rm -f "$tmp" "$tmp.err"' EXIT
cpu=$(lscpu | sed -n 's/^Model name: *//p' | head -1)
{
  echo "# csipos benchmarks"
  echo
  echo "Written by \`bash bench/run_all.sh\` on $(date -u +%Y-%m-%d) at $(git -C "$here/.." describe --always --dirty 2>/dev/null || echo "an unknown commit") (the build in \`$build\`):"
  echo "$cpu, $(nproc) cores, $(free -g | awk '/^Mem:/ {print $2}') GB RAM. Medians of $RUNS runs; ratios are csipos / peer,"
  echo "measured in the same run. Peers: \`bench/peers/\`, each written as a competent NumPy/SciPy/PyTorch user would"
  echo "(single precision, vectorised, warmed up, the allocator policy csipos uses, the best of 1 and 2 threads)."
  echo
  bash "$here/run_features_bench.sh" "$build"
  echo
  bash "$here/run_cli_bench.sh" "$build"
  echo
  bash "$here/run_sim_bench.sh" "$build"
  echo
  RUNS=$(( RUNS < 3 ? RUNS : 3 )) bash "$here/run_nn_bench.sh" "$build"
  echo
  bash "$here/run_locate_bench.sh" "$build"
  echo
  RUNS=$(( RUNS < 3 ? RUNS : 3 )) bash "$here/run_train_bench.sh" "$build"
  echo
  # The parse runs on a reference capture of ../shared/fixtures (or CSIPOS_FIXTURES_DIR).
  if ! bash "$here/run_parse_bench.sh" "$build" 2> "$tmp.err"; then
    echo "## Capture parsing"
    echo
    echo "Not measured: $(cat "$tmp.err")"
  fi
} > "$tmp"
mv "$tmp" "$out"
rm -f "$tmp.err"
trap - EXIT
echo "wrote $out"
