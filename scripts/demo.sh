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
for type in autocorr autocorr-freq; do
  "$csipos" features --in "$out/lab-los/train.h5" --out "$out/lab-los/features-$type.h5" --type "$type"
done
build/bench/feature_similarity lab-los 300 | tee "$out/feature-similarity.md"
echo
echo "datasets in $out/<scenario>/{train,test}.h5, features in $out/lab-los/features-*.h5;"
echo "channel statistics in $out/channel-stats.md, feature similarity in $out/feature-similarity.md"
