#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Configures and builds csipos in Release (ccache-backed) into BUILD_DIR (default: build).
#   bash scripts/build.sh [extra cmake -D options]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD_DIR:-$root/build}
jobs=${JOBS:-$(nproc)}
# ccache keys on paths relative to the clone, and not on the build directory, so a fresh clone
# in another folder (CI's) reuses the objects an earlier build of the same sources made.
export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$root} CCACHE_NOHASHDIR=${CCACHE_NOHASHDIR:-1}
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build "$build" -j "$jobs"
