#!/bin/sh
# Streaming benchmark: for each N, a fresh ddrive-server and the load client with N sessions
# at 1x (one stream each, loopback only). Prints one JSON line per N.
# Usage: tests/bench/server/stream_bench.sh BUILD_DIR [DURATION_S] N...
set -eu
build=${1:?build directory}
duration=${2:-20}
shift 2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
token=streamtoken0123456789abcdef
for n in "$@"; do
  "$build/server/ddrive-server" --port 0 --token "$token" --rate-limit 0 --log-level warn \
    --max-sessions $((n + 10)) --max-connections $((n + 100)) --data-dir "$work/data" \
    >"$work/server.out" 2>"$work/server.err" &
  pid=$!
  for _ in $(seq 50); do grep -q listening "$work/server.out" 2>/dev/null && break; sleep 0.1; done
  port=$(sed -n 's/.*127\.0\.0\.1:\([0-9]*\).*/\1/p' "$work/server.out" | head -1)
  "$build/tests/bench/server/ddrive-stream-load" --port "$port" --token "$token" \
    --sessions "$n" --duration "$duration" --server-pid "$pid" || true
  kill -TERM "$pid"
  wait "$pid" || true
done
