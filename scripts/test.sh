#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The whole test suite: set-up, Release build, every ctest, then the non-Torch unit tests again
# under AddressSanitizer + UndefinedBehaviorSanitizer, then a short libFuzzer run of every capture
# parser (scripts/fuzz.sh). This is the README's test command and what .ci/run calls.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
start=$(date +%s)
bash scripts/setup.sh
bash scripts/build.sh
(cd build && ctest --output-on-failure -j "$(nproc)")
release_done=$(date +%s)

if [[ "${CSIPOS_SKIP_SANITIZERS:-0}" != 1 ]]; then
  echo "== sanitizer build (address;undefined) without LibTorch: every non-Torch test and command"
  # -O1 -g1: line tables are all the sanitizers' stack traces need, and the build is the
  # slow part of this stage.
  BUILD_DIR="$root/build-asan" bash scripts/build.sh -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1" "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O1 -g1" \
    "-DCSIPOS_SANITIZE=address;undefined" -DCSIPOS_BUILD_BENCH=OFF -DCSIPOS_BUILD_APPS=ON \
    -DCSIPOS_WITH_TORCH=OFF -DCSIPOS_WITH_PYTHON=OFF
  (cd build-asan && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
     ctest --output-on-failure -j "$(nproc)" -LE torch)
fi
sanitizer_done=$(date +%s)
if [[ "${CSIPOS_SKIP_FUZZ:-0}" != 1 ]]; then
  echo "== short fuzzing run of the capture parsers"
  bash scripts/fuzz.sh "${CSIPOS_FUZZ_SECONDS:-10}"
fi
end=$(date +%s)
echo "test.sh: release suite $((release_done - start)) s, sanitizer suite $((sanitizer_done - release_done)) s," \
     "fuzzing $((end - sanitizer_done)) s"
