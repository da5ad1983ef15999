#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Bad input gets one clear line on stderr naming the thing, a non-zero exit, and no output file.
set -euo pipefail
csipos=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

# expect_error "substring" command...
expect_error() {
  local want=$1; shift
  set +e
  "$@" > "$work/stdout" 2> "$work/stderr"
  local rc=$?
  set -e
  [[ $rc -ne 0 ]] || fail "'$*' exited 0"
  grep -qF -- "$want" "$work/stderr" || fail "'$*': expected '$want' in stderr, got: $(cat "$work/stderr")"
  [[ $(wc -l < "$work/stderr") -le 2 ]] || fail "'$*': more than one error line: $(cat "$work/stderr")"
}

# One style, "csipos <command>: <what>: <why>"; usage errors exit 2, runtime errors 1.
exit_code() { set +e; "$@" > /dev/null 2> "$work/stderr"; local rc=$?; set -e; echo $rc; }
[[ $(exit_code "$csipos" simulate --scenario lab-los) -eq 2 ]] || fail "a missing option is a usage error (exit 2)"
[[ $(exit_code "$csipos" simulate --scenario lab-los --out "$work/x" --train 0) -eq 2 ]] || fail "--train 0: exit 2"
[[ $(exit_code "$csipos" inspect "$work/missing.h5") -eq 1 ]] || fail "a missing file is a runtime error (exit 1)"
grep -qF "csipos inspect: cannot read '$work/missing.h5'" "$work/stderr" || fail "message style: $(cat "$work/stderr")"
[[ $(exit_code "$csipos" --version) -eq 0 ]] || fail "--version exits 0"

# A command whose executable is not beside csipos says which one is missing (exit 1).
mkdir "$work/alone" && cp "$csipos" "$work/alone/csipos"
for cmd in import:csipos-capture agent:csipos-agent fusion-service:csipos-live train:csipos-model; do
  [[ $(exit_code "$work/alone/csipos" "${cmd%%:*}" --help) -eq 1 ]] || fail "${cmd%%:*} without ${cmd##*:}: exit 1"
  grep -qF "csipos ${cmd%%:*}: " "$work/stderr" && grep -qF "$work/alone/${cmd##*:}' is missing" "$work/stderr" ||
    fail "${cmd%%:*} without ${cmd##*:}: $(cat "$work/stderr")"
done
# Beside csipos, the same --help as the executable that runs it.
for cmd in import match export-nexmon agent fusion-service; do
  "$csipos" "$cmd" --help > /dev/null || fail "csipos $cmd --help"
done

expect_error "unknown scenario 'garage'; presets are lab-los" "$csipos" simulate --scenario garage --out "$work/x"
expect_error "--out DIR is required" "$csipos" simulate --scenario lab-los
expect_error "cannot read 'missing.json'" "$csipos" simulate --config missing.json --out "$work/x"
echo '{"preset": "lab-los", "room": {"colour": "blue"}}' > "$work/typo.json"
expect_error "scenario.room.colour is not a known field" "$csipos" simulate --config "$work/typo.json" --out "$work/x"
echo '{"preset": "lab-los", "aps": [{"position_m": [9, 1, 1]}]}' > "$work/outside.json"
expect_error "scenario.aps[0].position_m = (9, 1, 1) lies outside" "$csipos" simulate --config "$work/outside.json" --out "$work/x"
[[ ! -e "$work/x" ]] || fail "an invalid scenario created output"

expect_error "cannot read 'nope.h5': no such file" "$csipos" inspect nope.h5
echo "not hdf5" > "$work/text.h5"
expect_error "not an HDF5 file" "$csipos" inspect "$work/text.h5"
"$csipos" simulate --scenario lab-los --out "$work/ok" --train 100 --test 20 >/dev/null 2>&1
head -c 100000 "$work/ok/train.h5" > "$work/cut.h5"
expect_error "cannot read '$work/cut.h5'" "$csipos" inspect "$work/cut.h5"

# A capture imported as another format: the error says which format the file is.
"$csipos" export-nexmon --in "$work/ok/test.h5" --out-dir "$work/frames" >/dev/null
pcap=$work/frames/$(ls "$work/frames" | grep pcap | head -1)
expect_error "no rows to write (read 6 packets, kept 0 rows; dropped: 5 not a beamforming record, 1 truncated record at the end of the file); '$pcap' reads as a pcap (Nexmon) capture (csipos import nexmon)" \
  "$csipos" import intel5300 --capture "$pcap" --position 1 1 --out "$work/x.h5"
printf 'type,role,mac\nCSI_DATA,STA,aa:bb:cc:dd:ee:ff\n' > "$work/esp.csv"
expect_error "'$work/esp.csv' reads as an ESP32-CSI-Tool capture (csipos import esp32)" \
  "$csipos" import nexmon --capture "$work/esp.csv" --position 1 1 --out "$work/x.h5"
[[ ! -e $work/x.h5 ]] || fail "a refused import wrote its output"

# An existing good file survives a failed overwrite attempt.
cp "$work/ok/train.h5" "$work/keep.h5"
chmod 500 "$work/ok"
if [[ $(id -u) -ne 0 ]]; then
  expect_error "cannot create" "$csipos" simulate --scenario lab-los --out "$work/ok" --train 100 --test 20
fi
chmod 700 "$work/ok"
cmp "$work/ok/train.h5" "$work/keep.h5" || fail "good file changed"
# An interrupted command leaves no half-written file: SIGTERM during simulate removes
# train.h5.partial and ends the process as SIGTERM does (status 143). (SIGINT is ignored by a
# background job of a script, and csipos leaves an ignored signal ignored.)
"$csipos" simulate --scenario lab-los --out "$work/int" --train 16000 --test 100 > /dev/null 2>&1 &
pid=$!
for _ in $(seq 200); do [[ -e "$work/int/train.h5.partial" ]] && break; sleep 0.05; done
[[ -e "$work/int/train.h5.partial" ]] || fail "simulate never started writing"
kill -TERM "$pid"
set +e; wait "$pid"; rc=$?; set -e
[[ $rc -eq 143 ]] || fail "SIGTERM: status $rc, not 143"
[[ -z "$(ls -A "$work/int")" ]] || fail "SIGTERM left files behind: $(ls "$work/int")"

# SIGPIPE (a reader that went away) removes the partial outputs too, and says why (status 141).
"$csipos" simulate --scenario lab-los --out "$work/pipe" --train 200000 --test 1 > /dev/null 2> "$work/pipe.txt" &
pid=$!
for ((i = 0; i < 100; i++)); do compgen -G "$work/pipe/*.partial" > /dev/null && break; sleep 0.05; done
kill -PIPE "$pid"
set +e; wait "$pid"; rc=$?; set -e
[[ $rc -eq 141 ]] || fail "SIGPIPE: status $rc, not 141"
[[ -z "$(ls -A "$work/pipe")" ]] || fail "SIGPIPE left files behind: $(ls "$work/pipe")"
grep -q "output pipe closed (SIGPIPE): stopped; unfinished output files removed" "$work/pipe.txt" || fail "SIGPIPE: $(cat "$work/pipe.txt")"
# A command whose output files are complete when stdout closes lost only its last line: said so.
/usr/bin/python3 - "$csipos" "$work" <<'PY'
import os, subprocess, sys
r, w = os.pipe()
os.close(r)  # the reader is gone before the command writes its first line to stdout
with open(f"{sys.argv[2]}/piped.txt", "w") as err:
    rc = subprocess.run([sys.argv[1], "simulate", "--scenario", "lab-los", "--out", f"{sys.argv[2]}/piped", "--train", "20",
                         "--test", "5"], stdout=w, stderr=err, restore_signals=True).returncode
assert rc == -13, rc  # SIGPIPE, as for any command whose reader left
PY
grep -q "output pipe closed (SIGPIPE): stopped; no output file was unfinished (those written are complete)" "$work/piped.txt" &&
  "$csipos" inspect "$work/piped/test.h5" > /dev/null || fail "SIGPIPE after the files: $(cat "$work/piped.txt")"

# Numbers checked where they enter: no wrap-around, no overflow, no room beyond indoor sizes (a run
# the disk cannot hold: cli_data_safety).
echo '{"preset": "lab-los", "default_num_train": 4294967396}' > "$work/wrap.json"
expect_error "cannot read scenario '$work/wrap.json': scenario.default_num_train = 4294967396 is outside the integers" \
  "$csipos" simulate --config "$work/wrap.json" --out "$work/w"
echo '{"preset": "lab-los", "carrier_hz": 1e999}' > "$work/inf.json"
expect_error "cannot read scenario '$work/inf.json': number overflow parsing '1e999'" "$csipos" simulate --config "$work/inf.json" --out "$work/w"
echo '{"preset": "lab-los", "room": {"size_m": [1e20, 7, 3]}}' > "$work/huge.json"
expect_error "scenario.room.size_m = (1e+20, 7, 3) m; each side must be at most 1000 m" "$csipos" simulate --config "$work/huge.json" --out "$work/w"

echo "cli_bad_input: ok"
