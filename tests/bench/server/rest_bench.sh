#!/bin/sh
# REST benchmark: GET /api/v1/sessions/{id} on ddrive-server against nginx serving a static
# JSON file of the same size, both under the same wrk run (loopback only); then the
# end-to-end time of POST /api/v1/simulate for a 60 s figure-8.
# Usage: tests/bench/server/rest_bench.sh BUILD_DIR [SECONDS]
set -eu
build=${1:?build directory}
seconds=${2:-10}
server="$build/server/ddrive-server"
work=$(mktemp -d)
token=benchtoken0123456789abcdef
cleanup() {
  [ -n "${server_pid:-}" ] && kill "$server_pid" 2>/dev/null || true
  [ -f "$work/nginx.pid" ] && kill "$(cat "$work/nginx.pid")" 2>/dev/null || true
  sleep 0.2
  rm -rf "$work"
}
trap cleanup EXIT

"$server" --port 0 --token "$token" --rate-limit 0 ${DDRIVE_BENCH_ARGS:-} --data-dir "$work/data" --log-level warn \
  >"$work/server.out" 2>"$work/server.err" &
server_pid=$!
for _ in $(seq 50); do grep -q listening "$work/server.out" 2>/dev/null && break; sleep 0.1; done
port=$(sed -n 's/.*127\.0\.0\.1:\([0-9]*\).*/\1/p' "$work/server.out" | head -1)
auth="Authorization: Bearer $token"
base="http://127.0.0.1:$port/api/v1"
id=$(curl -sf -H "$auth" -X POST "$base/sessions" -d '{}' | sed 's/^{"id":"\([0-9a-f]*\)".*/\1/')
curl -sf -H "$auth" -X POST "$base/sessions/$id/start" -d '{"rate":"max"}' >/dev/null
sleep 0.5
mkdir -p "$work/www"
curl -sf -H "$auth" "$base/sessions/$id" >"$work/www/session.json"
bytes=$(wc -c <"$work/www/session.json")

nginx_port=$((port + 1))
mkdir -p "$work/nginx"
cat >"$work/nginx.conf" <<CONF
worker_processes auto;
pid $work/nginx.pid;
error_log $work/nginx/error.log;
events { worker_connections 4096; }
http {
  access_log off;
  client_body_temp_path $work/nginx;
  proxy_temp_path $work/nginx;
  fastcgi_temp_path $work/nginx;
  uwsgi_temp_path $work/nginx;
  scgi_temp_path $work/nginx;
  server {
    listen 127.0.0.1:$nginx_port;
    root $work/www;
    location / { default_type application/json; }
  }
}
CONF
/usr/sbin/nginx -p "$work/nginx" -c "$work/nginx.conf" -g 'daemon on;' 2>/dev/null
sleep 0.3

rps() { sed -n 's/^Requests\/sec: *\([0-9.]*\).*/\1/p'; }
nginx_rps=$(wrk -t2 -c64 -d"${seconds}s" "http://127.0.0.1:$nginx_port/session.json" | rps)
ddrive_rps=$(wrk -t2 -c64 -d"${seconds}s" -H "$auth" "$base/sessions/$id" | rps)
ratio=$(echo "$ddrive_rps $nginx_rps" | awk '{printf "%.2f", $1 / $2}')

# A 60 s figure-8 through POST /simulate, end to end (median of 21, in ms).
sim_ms=$(for _ in $(seq 21); do
  curl -s -o /dev/null -w '%{time_total}\n' -H "$auth" -X POST "$base/simulate" -d '{"duration":60}'
done | sort -n | sed -n 11p | awk '{printf "%.2f", $1 * 1000}')
sim_bytes=$(curl -s -H "$auth" -X POST "$base/simulate" -d '{"duration":60}' | wc -c)

printf '{"body_bytes":%s,"nginx_rps":%s,"ddrive_rps":%s,"ratio":%s,"simulate_60s_figure8_ms":%s,"simulate_bytes":%s}\n' \
  "$bytes" "$nginx_rps" "$ddrive_rps" "$ratio" "$sim_ms" "$sim_bytes"
