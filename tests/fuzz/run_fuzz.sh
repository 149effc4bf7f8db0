#!/bin/sh
# Builds the fuzz preset and runs each target for a bounded time (default 30 s) from the seed
# corpus. Usage: tests/fuzz/run_fuzz.sh [SECONDS]
set -eu
root=$(cd "$(dirname "$0")/../.." && pwd)
seconds=${1:-30}
cmake --preset fuzz -S "$root" >/dev/null
cmake --build "$root/build/fuzz" -j2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for target in decode_config request; do
  corpus="$work/$target"
  seeds="$root/tests/fuzz/corpus/${target#decode_}"
  mkdir -p "$corpus"
  cp "$seeds"/* "$corpus"/
  "$root/build/fuzz/tests/fuzz/fuzz_$target" -max_total_time="$seconds" -max_len=4096 \
    -timeout=10 -rss_limit_mb=2048 "$corpus"
done
