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

echo '{"plant": {"motor_lag": 0.06, "latency": 0.05, "encoder_ticks": 1440}}' >"$work/lab.json"
"$sim" run "$work/lab.json" --csv "$work/lab.csv" >/dev/null
check "a realistic run adds the true pose to the csv" "head -1 '$work/lab.csv' | grep -q ',measured_right,tau,x_true,y_true,theta_true$'"

"$sim" compare --csv "$work/scores.csv" >"$work/card.json"
check "compare runs the standard suite" "[ $? -eq 0 ] && grep -q '\"variant\": \"report LQR\"' '$work/card.json'"
# A row per run of the JSON's (a scenario without a random plant runs once for all seeds).
check "compare csv has a row per run" "[ \$((\$(wc -l <'$work/scores.csv') - 1)) -eq \$(grep -c '\"weight\":' '$work/card.json') ]"
"$sim" compare --print-suite >"$work/suite.json"
"$sim" compare "$work/suite.json" --markdown >"$work/card.md"
check "a printed suite runs as a file, as markdown" "grep -q '^| report LQR |' '$work/card.md' && grep -q '^| figure-8, ideal |' '$work/card.md'"
echo '{"scenarios": [{"name": "a", "config": {"lqr": {"r": [0, 1]}}}]}' >"$work/bad-suite.json"
"$sim" compare "$work/bad-suite.json" 2>"$work/err.txt"
check "a bad suite exits 2 naming the field" "[ $? -eq 2 ] && grep -q '/scenarios/0/config/lqr/r' '$work/err.txt'"

echo '{"constraints": {"enabled": true}}' >"$work/lab-figure8.json"
"$sim" check "$work/lab-figure8.json" >"$work/check.json"
check "check exits 1 for the figure-8 on the lab motors" "[ $? -eq 1 ] && grep -q '\"feasible\": false' '$work/check.json'"
echo '{"trajectory": {"x": {"curve": "t", "amplitude": 0.2}, "y": {"curve": "1", "amplitude": 0}}}' >"$work/line.json"
"$sim" check "$work/line.json" >/dev/null
check "check exits 0 for a line at 0.2 m/s" "[ $? -eq 0 ]"
check "run's summary carries the feasibility" "grep -q '\"feasibility\"' '$work/summary.json'"

# identify: a simulated plant's hidden truth, a recorded run, and bad options.
cat >"$work/truth.json" <<'JSON'
{"constraints": {"motor": {"left": {"forward": {"slope": 12, "deadband": 90}, "reverse": {"slope": 14, "deadband": 115}},
                           "right": {"forward": {"slope": 11, "deadband": 125}, "reverse": {"slope": 16, "deadband": 70}}}},
 "plant": {"motor_lag": [0.2, 0.1], "latency": 0.07, "encoder_ticks": 1440, "wheel_speed_noise": 0.03}}
JSON
"$sim" identify --plant "$work/truth.json" >"$work/identified.json"
check "identify --plant exits 0 with a plant block per wheel" "[ $? -eq 0 ] && grep -q '\"ok\": true' '$work/identified.json' && grep -q '\"motor_lag\": \[' '$work/identified.json' && grep -q '\"truth\"' '$work/identified.json'"
"$sim" identify "$work/lab.csv" >"$work/forward_only.json"
check "identify of a forward-only run fails naming the reverse motion" "[ $? -eq 1 ] && grep -q 'no reverse motion above the deadband' '$work/forward_only.json'"
"$sim" identify --plant "$work/truth.json" --amplitude 2 2>"$work/err.txt"
check "identify refuses an amplitude above 1 by name" "[ $? -eq 2 ] && grep -q '/amplitude' '$work/err.txt'"
"$sim" identify --plant "$work/truth.json" --signal sine 2>"$work/err.txt"
check "identify refuses an unknown signal" "[ $? -eq 2 ] && grep -q 'prbs, steps or chirp' '$work/err.txt'"

for output in csv mcap; do
  "$sim" run "$data/figure_eight.json" --$output /nonexistent/run.$output >/dev/null 2>"$work/err.txt"
  code=$?
  "$sim" run "$data/figure_eight.json" --$output /dev/full >/dev/null 2>>"$work/err.txt"
  check "--$output to a missing folder and to a full disk exits 2 naming each file" \
    "[ $code -eq 2 ] && [ $? -eq 2 ] && grep -q 'cannot write /nonexistent/run.$output' '$work/err.txt' && grep -q 'cannot write /dev/full' '$work/err.txt'"
done

echo "$((26 - failures)) passed, $failures failed"
[ "$failures" -eq 0 ]
