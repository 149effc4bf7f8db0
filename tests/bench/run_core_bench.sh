#!/usr/bin/env bash
# Core benchmarks with their SciPy peer, measured in the same run on the same machine.
#   tests/bench/run_core_bench.sh [BUILD_DIR]
set -euo pipefail
build=${1:-build/release}
bench="$build/tests/bench/ddrive_bench_core"
[ -x "$bench" ] || { echo "missing $bench: build the release preset first" >&2; exit 1; }
out=$(mktemp)
"$bench" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true \
  --benchmark_out="$out" --benchmark_out_format=json >/dev/null 2>"$out.context"
grep -E "^Run on|CPU|Load Average" "$out.context" || true
median() {  # median real time of a benchmark [ns]
  /usr/bin/python3 - "$out" "$1" <<'PY'
import json, sys
data = json.load(open(sys.argv[1]))
for b in data["benchmarks"]:
    if b["name"] == sys.argv[2] + "_median":
        scale = {"ns": 1, "us": 1e3, "ms": 1e6}[b["time_unit"]]
        print(b["real_time"] * scale)
PY
}
printf '%-40s %12s\n' benchmark median
for name in BM_GainRotated/v_0_3 BM_GainRotated/v_1e_5 BM_GainDirect/v_0_3 BM_GainDirect/v_1e_5 \
            BM_GainWarm BM_ClosedLoopEigenvalues BM_LqiGainDecoupled BM_LqiGainGeneral BM_FigureEight60s BM_FigureEight60sRealistic \
            BM_FigureEight60sGainsCold \
            BM_FigureEight60sGainsWarm BM_FigureEight60sGainsNearFloor; do
  ns=$(median "$name")
  printf '%-40s %10.3f us\n' "$name" "$(echo "$ns / 1000" | bc -l)"
done
scorecard="$build/tests/bench/ddrive_bench_scorecard"
if [ -x "$scorecard" ]; then
  "$scorecard" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true 2>/dev/null |
    grep _median
fi
if /usr/bin/python3 -c 'import scipy' 2>/dev/null; then
  scipy_us=$(/usr/bin/python3 "$(dirname "$0")/scipy_peer.py" 0.3)
  ours_ns=$(median BM_GainRotated/v_0_3)
  printf 'SciPy solve_discrete_are + gain: %s us; ddrive gain: %.3f us; ratio %.0fx\n' \
    "$scipy_us" "$(echo "$ours_ns / 1000" | bc -l)" "$(echo "$scipy_us * 1000 / $ours_ns" | bc -l)"
else
  echo "SciPy not installed (apt-get install python3-scipy): no peer figure"
fi
rm -f "$out" "$out.context"
