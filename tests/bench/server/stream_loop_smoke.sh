#!/bin/sh
# Smoke test of the soak's looping stream client against the real ddrive-server: two sessions
# loop until a run ends, the server is killed (SIGKILL) and started again on the same port and
# data folder, and the client, given a new session each, sees a run end again before `stop`.
#   stream_loop_smoke.sh DDRIVE_SERVER STREAM_LOOP
set -eu
work=$(mktemp -d)
token=loopsmoketoken0123456789abcdef
serve() {  # serve PORT
  "$1" --port "$2" --token "$token" --rate-limit 0 --log-level warn --data-dir "$work/data" \
    >"$work/out" 2>"$work/err" &
  pid=$!
  for _ in $(seq 100); do grep -q 127.0.0.1: "$work/out" 2>/dev/null && break; sleep 0.1; done
}
serve "$1" 0
port=$(sed -n 's/.*127\.0\.0\.1:\([0-9]*\).*/\1/p' "$work/out" | head -1)
[ -n "$port" ] || { echo "FAIL the server did not start"; cat "$work/err"; exit 1; }
mkfifo "$work/in"
"$2" --port "$port" --token "$token" --sessions 2 <"$work/in" >"$work/loop" &
loop=$!
exec 3>"$work/in"
trap 'kill -9 "$pid" "$loop" 2>/dev/null || true; rm -rf "$work"' EXIT
ends() { grep -c '^end ' "$work/loop" || true; }
# Each session runs 10-12 s at 1x: the first end within 20 s.
for _ in $(seq 200); do [ "$(ends)" -ge 1 ] && break; sleep 0.1; done
[ "$(ends)" -ge 1 ] || { echo "FAIL no run ended"; cat "$work/loop"; exit 1; }
before=$(ends)
echo window-open >&3
kill -9 "$pid"
wait "$pid" 2>/dev/null || true
serve "$1" "$port"
echo window-close >&3
for _ in $(seq 300); do [ "$(ends)" -gt "$before" ] && break; sleep 0.1; done
echo stop >&3
exec 3>&-
wait "$loop"
cat "$work/loop"
[ "$(ends)" -gt "$before" ] || { echo "FAIL no run ended after the restart"; exit 1; }
report=$(sed -n 's/^report //p' "$work/loop")
# Both streams failed at the kill and were opened again on new sessions: 4 opened.
echo "$report" | grep -q '"lost":0,' || { echo "FAIL frames lost"; exit 1; }
# When the late frames came ([second, frames, max ms]; none at all is an empty list).
echo "$report" | grep -q '"late_seconds":\[' || { echo "FAIL no late_seconds"; exit 1; }
echo "$report" | grep -q '"streams_opened":4,"stream_failures":2,' ||
  { echo "FAIL the streams were not opened again after the restart"; exit 1; }
kill -TERM "$pid"
echo "ok   the looping client went on through a server restart and reported"
