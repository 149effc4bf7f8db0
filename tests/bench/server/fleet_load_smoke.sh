#!/bin/sh
# Smoke test of the streaming load client's fleet watchers against the real ddrive-server:
# two sessions and one fleet stream client for a second. The client once crashed at its exit
# whenever it had fleet clients (they outlived their io_context), and the report was lost.
#   fleet_load_smoke.sh DDRIVE_SERVER LOAD_CLIENT
set -eu
work=$(mktemp -d)
token=fleetsmoketoken0123456789abcdef
"$1" --port 0 --token "$token" --rate-limit 0 --log-level warn --data-dir "$work/data" \
  >"$work/out" 2>"$work/err" &
pid=$!
trap 'kill -TERM "$pid" 2>/dev/null; rm -rf "$work"' EXIT
for _ in $(seq 100); do grep -q 127.0.0.1: "$work/out" 2>/dev/null && break; sleep 0.1; done
port=$(sed -n 's/.*127\.0\.0\.1:\([0-9]*\).*/\1/p' "$work/out" | head -1)
[ -n "$port" ] || { echo "FAIL the server did not start"; cat "$work/err"; exit 1; }
"$2" --port "$port" --token "$token" --sessions 2 --duration 1 --deadline 20 --server-pid "$pid" \
  --fleet-clients 1 --fleet-view map >"$work/report.json"
cat "$work/report.json"
# 2 sessions x 1 s / 0.05 s = 40 frames; at 5 Hz the fleet client sees about 5 summaries.
grep -q '"finished":2,"failed":0,"frames":40,"expected":40,"lost":0,"missing":0' "$work/report.json"
grep -q '"fleet_summaries":[1-9]' "$work/report.json"
echo "ok   the load client with a fleet watcher reported and exited cleanly"
