#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# csipos simulate writes both files for every preset; inspect summarises them; a --config file
# derived from --dump-config reproduces the preset byte for byte.
set -euo pipefail
csipos=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

for scenario in lab-los livingroom-nlos kitchen-nlos livingroom-multipoint; do
  "$csipos" simulate --scenario "$scenario" --out "$work/$scenario" --train 120 --test 30 --seed 3 \
    > "$work/out.txt" 2> "$work/err.txt"
  grep -q "wrote .*train.h5 (120 rows) and .*test.h5 (30 rows)" "$work/out.txt" || fail "$scenario summary"
  [[ -f "$work/$scenario/train.h5" && -f "$work/$scenario/test.h5" ]] || fail "$scenario files"
  ls "$work/$scenario" | grep -q partial && fail "$scenario left a partial file"
  "$csipos" inspect "$work/$scenario/test.h5" > "$work/inspect.txt"
  grep -q "samples         30 (2-D positions, timestamps)" "$work/inspect.txt" || fail "$scenario inspect samples"
  grep -q "W = 256" "$work/inspect.txt" || fail "$scenario inspect W"
  grep -q "trained tones   242 of 256 (subcarriers -122 .. 122)" "$work/inspect.txt" || fail "$scenario tones"
  grep -q "4 RX x 2 TX" "$work/inspect.txt" || fail "$scenario antennas"
  grep -qE "SNR ~ (2[89]|3[01])\.[0-9] dB" "$work/inspect.txt" || fail "$scenario SNR estimate near 30 dB: $(grep SNR "$work/inspect.txt")"
done
[[ $(grep -c "/ap/" <<<"$("$csipos" inspect "$work/livingroom-multipoint/train.h5")") == 2 ]] || fail "two APs"

# --dump-config round trip: the same scenario from a file gives identical data.
"$csipos" simulate --scenario lab-los --dump-config > "$work/lab.json"
"$csipos" simulate --config "$work/lab.json" --out "$work/from-config" --train 120 --test 30 --seed 3 2>/dev/null >/dev/null
cmp "$work/lab-los/train.h5" "$work/from-config/train.h5" || fail "config round trip changed the data"

# A file that starts from a preset and changes one field.
echo '{"preset": "lab-los", "impairments": {"snr_db": 10}}' > "$work/noisy.json"
"$csipos" simulate --config "$work/noisy.json" --out "$work/noisy" --train 120 --test 30 2>/dev/null >/dev/null
grep -qE "SNR ~ (9|10|11)\.[0-9] dB" <<<"$("$csipos" inspect "$work/noisy/train.h5")" || fail "snr override"
# Wi-Fi 6: any scenario as HE-SU 160 MHz (W = 2048), and a format nobody has.
"$csipos" simulate --scenario lab-los --bandwidth-mhz 160 --format he --out "$work/he" --train 20 --test 10 2>/dev/null >/dev/null
grep -q "bandwidth 160 MHz, W = 2048, spacing 78.1 kHz" <<<"$("$csipos" inspect "$work/he/train.h5")" || fail "HE160: $("$csipos" inspect "$work/he/train.h5")"
grep -q "trained tones   1992 of 2048" <<<"$("$csipos" inspect "$work/he/train.h5")" || fail "HE160 tones"
if "$csipos" simulate --scenario lab-los --format eht --out "$work/eht" 2> "$work/eht.txt"; then fail "--format eht accepted"; fi
grep -q "format: unknown OFDM format 'eht'; must be vht or he" "$work/eht.txt" || fail "--format eht: $(cat "$work/eht.txt")"
[[ ! -e $work/eht ]] || fail "--format eht left an output folder"
echo "cli_simulate_inspect: ok"
