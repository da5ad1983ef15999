# SPDX-License-Identifier: MIT
# Sourced by the live system's test and benchmark: a mosquitto broker of their own on a free
# loopback port. Sets `port` and `broker` (its pid; the caller's EXIT trap kills it).
#   start_mosquitto DIR [config line ...]   (writes DIR/mosquitto.conf and DIR/broker.log)
# Returns non-zero, the broker's log on stderr, when it does not come up within 5 s.
start_mosquitto() {
  local dir=$1
  shift
  port=$(/usr/bin/python3 -c "import socket; s = socket.socket(); s.bind(('127.0.0.1', 0)); print(s.getsockname()[1])")
  # Started as root, mosquitto would switch to its own user, which cannot read the caller's files.
  { echo "user $(id -un)"; echo "listener $port 127.0.0.1"; printf '%s\n' "$@"; } > "$dir/mosquitto.conf"
  mosquitto -c "$dir/mosquitto.conf" > "$dir/broker.log" 2>&1 &
  broker=$!
  local i
  # Up when it accepts connections and has logged "running" (which may come a moment after the
  # listener opens, on a loaded machine).
  for ((i = 0; i < 50; i++)); do
    /usr/bin/python3 -c "import socket; socket.create_connection(('127.0.0.1', $port), 0.2)" 2>/dev/null &&
      grep -q "running" "$dir/broker.log" && break
    sleep 0.1
  done
  if ! kill -0 "$broker" 2>/dev/null || ! grep -q "running" "$dir/broker.log"; then
    echo "mosquitto did not start: $(cat "$dir/broker.log")" >&2
    return 1
  fi
}

# Starts the broker of DIR again on the same port and configuration (after it was stopped).
restart_mosquitto() {
  local dir=$1
  mosquitto -c "$dir/mosquitto.conf" >> "$dir/broker.log" 2>&1 &
  broker=$!
  local i
  for ((i = 0; i < 50; i++)); do
    /usr/bin/python3 -c "import socket; socket.create_connection(('127.0.0.1', $port), 0.2)" 2>/dev/null && return 0
    sleep 0.1
  done
  echo "mosquitto did not restart: $(tail -5 "$dir/broker.log")" >&2
  return 1
}

# The users and ACLs of site "lab" (docs/deploy.md): fusion reads reports and writes positions,
# apN writes only AP N's reports; DIR/<user>.pw holds each password, DIR/passwd and DIR/acl the
# broker's files (start_mosquitto ... "password_file DIR/passwd" "acl_file DIR/acl").
#   write_lab_users DIR
write_lab_users() {
  local dir=$1 u
  for u in fusion ap1 ap2; do echo "pw-$u" > "$dir/$u.pw"; chmod 600 "$dir/$u.pw"; done
  mosquitto_passwd -b -c "$dir/passwd" fusion pw-fusion 2>/dev/null
  mosquitto_passwd -b "$dir/passwd" ap1 pw-ap1 2>/dev/null
  mosquitto_passwd -b "$dir/passwd" ap2 pw-ap2 2>/dev/null
  cat > "$dir/acl" <<ACL
user fusion
topic read csipos/v1/lab/reports/#
topic write csipos/v1/lab/positions/#
user ap1
topic write csipos/v1/lab/reports/AP1/#
user ap2
topic write csipos/v1/lab/reports/AP2/#
ACL
}

# The start of a live test: skipped (exit 77) when a tool it needs is missing; then `work`, `broker`,
# `pids` and the EXIT trap (stop_everything).
#   begin_live_test [TOOL ...]   (mosquitto and mosquitto_passwd always)
begin_live_test() {
  local tool
  for tool in mosquitto mosquitto_passwd "$@"; do
    command -v "$tool" >/dev/null || { echo "skipped: '$tool' is not installed (scripts/setup.sh installs it)"; exit 77; }
  done
  work=$(mktemp -d)
  broker=
  pids=()
  trap stop_everything EXIT
}

# An EXIT trap for scripts that start processes: kills those in the `pids` array and the broker,
# waits for them, removes `work` (kept, and named, when KEEP is set).
#   work=$(mktemp -d); broker=; pids=(); trap stop_everything EXIT
stop_everything() {
  local p
  # (a test may have frozen the broker with SIGSTOP: a stopped process would never take its TERM)
  for p in "${pids[@]}" $broker; do kill -CONT "$p" 2>/dev/null || true; kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  if [[ -n ${KEEP:-} ]]; then echo "kept $work"; else rm -rf "$work"; fi
}
