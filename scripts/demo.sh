#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The README's main job: set up, build, simulate the paper's scenarios on the built-in
# simulator, inspect them and measure the channel statistics. Output in OUT (default: out/).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
out=${OUT:-$root/out}
bash scripts/setup.sh
bash scripts/build.sh
csipos=build/apps/csipos/csipos
mkdir -p "$out"
for scenario in lab-los livingroom-nlos kitchen-nlos livingroom-multipoint; do
  "$csipos" simulate --scenario "$scenario" --out "$out/$scenario" --train 4000 --test 1000
  "$csipos" inspect "$out/$scenario/train.h5"
done
"$csipos" sim-stats --all --positions 300 | tee "$out/channel-stats.md"
echo
echo "datasets in $out/<scenario>/{train,test}.h5; channel statistics in $out/channel-stats.md"
