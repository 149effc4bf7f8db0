#!/usr/bin/env bash
# The soak and fault harness: tests/soak/run.sh MINUTES [--robots N] [--streams M] [--seed S]
# [--build DIR] [--out DIR] [--warmup S] [--fault-every S] [--lap S] [--server-kills K]
# Prints the JSON report (also written to OUT/report.json, with OUT/rss.svg) and exits 1 when
# a criterion fails. Binaries from --build (default build/release) or DDRIVE_SERVER_BIN,
# DDRIVE_ROBOT_BIN and DDRIVE_STREAM_LOOP_BIN (the simulated sessions' streams).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
exec node "$here/soak.mjs" "$@"
