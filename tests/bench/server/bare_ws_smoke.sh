#!/bin/sh
# Smoke test of the streaming benchmark's parts: the bare baseline starts and serves one load
# client a short run (10 frames and the finished message, nothing lost).
#   bare_ws_smoke.sh BARE_SERVER LOAD_CLIENT
set -eu
work=$(mktemp -d)
"$1" --port 0 --threads 1 >"$work/out" 2>"$work/err" &
pid=$!
trap 'kill -TERM "$pid" 2>/dev/null; rm -rf "$work"' EXIT
for _ in $(seq 100); do grep -q listening "$work/out" 2>/dev/null && break; sleep 0.1; done
port=$(sed -n 's/.*listening on port \([0-9]*\).*/\1/p' "$work/out")
[ -n "$port" ] || { echo "FAIL the baseline did not start"; cat "$work/err"; exit 1; }
"$2" --port "$port" --token unused --sessions 1 --duration 0.5 --deadline 20 --server-pid "$pid" \
  >"$work/report.json"
cat "$work/report.json"
grep -q '"finished":1,"failed":0,"frames":10,"expected":10,"lost":0,"missing":0' "$work/report.json"
echo "ok   the baseline served one client 10 frames"
