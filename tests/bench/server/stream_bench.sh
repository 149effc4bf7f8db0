#!/bin/sh
# Streaming benchmark: for each N, a fresh ddrive-server and the load client with N sessions
# at 1x (one stream each, loopback only), then the bare Beast WebSocket baseline
# (ddrive-bare-ws-server: the same frame bytes at the same rate, nothing else) under the same
# load. Prints one JSON line per server and N, with "server":"ddrive" or "bare".
# With BEFORE_SERVER=PATH, that ddrive-server binary (an older build) runs first as "before".
# With FLEET=K, K fleet stream clients (FLEET_VIEW=map|full, map by default) watch ddrive's
# 5 Hz summaries, their lateness reported too, each against its own tick's time, with the
# summaries dropped for them (fleet_skipped) and never sent (fleet_overdue) counted apart (the
# bare server has no fleet stream).
# With ROUNDS=R, each N runs R rounds, the order of the servers rotating by one each round
# (a machine that slows down or speeds up over a series then weighs on every server alike).
# Usage: tests/bench/server/stream_bench.sh BUILD_DIR [DURATION_S] N...
set -eu
build=${1:?build directory}
duration=${2:-20}
shift 2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
token=streamtoken0123456789abcdef
rounds=${ROUNDS:-1}
load() {  # load NAME PORT PID N
  fleet=""
  [ "$1" = bare ] || fleet="--fleet-clients ${FLEET:-0} --fleet-view ${FLEET_VIEW:-map}"
  printf '{"server":"%s","round":%d,"load_average":"%s",' "$1" "$round" \
    "$(cut -d' ' -f1-3 /proc/loadavg)"
  "$build/tests/bench/server/ddrive-stream-load" --port "$2" --token "$token" \
    --sessions "$4" --duration "$duration" --server-pid "$3" $fleet | sed 's/^{//' || true
}
wait_port() {  # wait_port FILE: the port the startup line names
  for _ in $(seq 100); do grep -q listening "$1" 2>/dev/null && break; sleep 0.1; done
  sed -n 's/.*127\.0\.0\.1:\([0-9]*\).*/\1/p; s/.*listening on port \([0-9]*\).*/\1/p' "$1" | head -1
}
ddrive() {  # ddrive NAME BINARY N
  n=$3
  "$2" --port 0 --token "$token" --rate-limit 0 --log-level warn \
    --max-sessions $((n + 10)) --max-connections $((n + 100)) --data-dir "$work/data" \
    >"$work/server.out" 2>"$work/server.err" &
  pid=$!
  load "$1" "$(wait_port "$work/server.out")" "$pid" "$n"
  kill -TERM "$pid"
  wait "$pid" || true
  rm -rf "$work/data"
}
bare() {  # bare N
  "$build/tests/bench/server/ddrive-bare-ws-server" --port 0 >"$work/bare.out" 2>"$work/bare.err" &
  pid=$!
  load bare "$(wait_port "$work/bare.out")" "$pid" "$1"
  kill -TERM "$pid"
  wait "$pid" || true
}
run() {  # run SERVER N
  case $1 in
    before) ddrive before "$BEFORE_SERVER" "$2" ;;
    ddrive) ddrive ddrive "$build/server/ddrive-server" "$2" ;;
    bare) bare "$2" ;;
  esac
}
servers="ddrive bare"
[ -z "${BEFORE_SERVER:-}" ] || servers="before ddrive bare"
for n in "$@"; do
  round=1
  order=$servers
  while [ "$round" -le "$rounds" ]; do
    for server in $order; do run "$server" "$n"; done
    first=${order%% *}
    order="${order#* } $first"
    round=$((round + 1))
  done
done
