#!/usr/bin/env bash
# ddrive-sim as a user runs it: exit codes, the JSON summary, the CSV, and errors naming fields.
#   sim_cli_test.sh PATH/TO/ddrive-sim DATA_DIR
set -u
sim=$1 data=$2 work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
check() { if eval "$2"; then echo "ok   $1"; else echo "FAIL $1"; failures=$((failures + 1)); fi; }

"$sim" run "$data/figure_eight.json" --csv "$work/frames.csv" >"$work/summary.json"
check "run exits 0" "[ $? -eq 0 ]"
check "summary names the stop" "grep -q '\"stop_reason\": \"duration\"' '$work/summary.json'"
check "summary has 400 steps" "grep -q '\"steps\": 400' '$work/summary.json'"
check "csv has a header and 400 rows" "[ \$(wc -l <'$work/frames.csv') -eq 401 ]"
check "csv header" "head -1 '$work/frames.csv' | grep -q '^step,t,x,y,theta,x_ref,y_ref,theta_ref,error,v,omega,omega_left,omega_right,cmd_left,cmd_right,saturated,waypoint'"

echo '{"initial_pose": {"theta": 4}}' >"$work/bad.json"
"$sim" run "$work/bad.json" 2>"$work/err.txt"
check "bad theta exits 2" "[ $? -eq 2 ]"
check "bad theta names the field" "grep -q '/initial_pose/theta' '$work/err.txt'"
echo '{"lqr": {"q": [1, 1, 1], "r": [1, 1]}, "dt": 0.05, "wheel": 3}' >"$work/unknown.json"
"$sim" run "$work/unknown.json" 2>"$work/err.txt"
check "unknown field exits 2 and is named" "[ $? -eq 2 ] && grep -q '/wheel: unknown field' '$work/err.txt'"
echo '{"dt": ' >"$work/broken.json"
"$sim" run "$work/broken.json" 2>"$work/err.txt"
check "broken JSON exits 2" "[ $? -eq 2 ] && grep -q 'is not JSON' '$work/err.txt'"

"$sim" gain --v=-0.5 --theta 0.3 --dt 0.05 --q 1,1,1 --r 1,1 >"$work/gain.json"
check "gain exits 0" "[ $? -eq 0 ]"
check "gain prints K, P, eigenvalues" "grep -q '\"K\"' '$work/gain.json' && grep -q '\"P\"' '$work/gain.json' && grep -q '\"eigenvalues\"' '$work/gain.json'"
"$sim" gain --q 1,0,1 2>"$work/err.txt"
check "gain rejects a zero Q diagonal" "[ $? -eq 2 ] && grep -q 'positive diagonal' '$work/err.txt'"

echo "$((12 - failures)) passed, $failures failed"
[ "$failures" -eq 0 ]
