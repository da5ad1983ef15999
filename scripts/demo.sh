#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The README's main job: set up, build, and run the paper's experiments on the built-in
# simulator - the multi-point multi-antenna experiment (two APs x two TX antennas: four
# probability-map networks, every fusion method, the stacked network) on the two-AP living room,
# and the feature/output comparison (the paper's Fig. "compare") on the LoS lab - each writing a
# report with tables and plots. Output in OUT (default: out/).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
out=${OUT:-$root/out}
# The recipe that buys the most accuracy in ten minutes on 2 cores (docs/accuracy.md, "Error per
# second"): a long campaign - 64,000 rows, 1.8 simulated hours of survey - on networks of half
# the paper's widths for 15 epochs, beat the paper's widths on a quarter of the rows for 30 at
# equal training seconds (9.6 against 15.7 cm on lab-los). The compare suite's six networks
# get half the campaign. bf16 products where the CPU has them (csipos train --precision auto).
rows=${DEMO_TRAIN_ROWS:-64000}
compare_rows=${DEMO_COMPARE_ROWS:-$(( rows / 2 ))}
epochs=${DEMO_EPOCHS:-15}
read -r -a hidden <<< "${DEMO_HIDDEN:-512 256 256 128 128}"
bash scripts/setup.sh
bash scripts/build.sh
csipos=build/apps/csipos/csipos
mkdir -p "$out"
start=$(date +%s)
"$csipos" experiment --scenario livingroom-multipoint --suite multi-point-multi-antenna \
  --train-rows "$rows" --test-rows 1500 --epochs "$epochs" --hidden "${hidden[@]}" --out "$out/multipoint"
"$csipos" experiment --scenario lab-los --suite compare --train-rows "$compare_rows" --test-rows 1500 \
  --epochs "$epochs" --hidden "${hidden[@]}" --out "$out/compare"
"$csipos" sim-stats --all --positions 300 > "$out/channel-stats.md"
end=$(date +%s)
cat > "$out/README.md" <<MD
# csipos main job

- [multipoint/results.md](multipoint/results.md): two APs x two TX antennas on the simulated
  two-AP living room - four networks, averaging, probability conflation, Gaussian conflation, NN
  fusion, and one network on the stacked features (the paper's Fig. 11).
- [compare/results.md](compare/results.md): conventional vs. the paper's features, coordinates vs.
  probability maps, on the simulated LoS lab (the paper's Fig. "compare"), plus the
  offset-invariant features.
- [channel-stats.md](channel-stats.md): the simulator's channel statistics per scenario.

$rows training rows in the two-AP room, $compare_rows in the LoS lab; $epochs epochs on hidden widths
${hidden[*]}; $(( end - start )) s on $(nproc) cores.
MD
echo
echo "main job done in $(( end - start )) s. Report: $out/README.md"
echo "  $out/multipoint/results.md (+ plots/), $out/compare/results.md (+ plots/), $out/channel-stats.md"
