#!/usr/bin/env python3
"""The tuner's goals, measured: the standard suite's four lab-robot scenarios (figure-8,
forward-backward, sine path, the fast line 1 rad off) with seeds 1 and 2, the "all" variant
as the base, the default parameters, objective and budget (300 evaluations).

For each search seed 1..5 it runs `ddrive-sim tune` with the NLopt search and with random
search (the same budget, seed and objective), and prints one Markdown table: the tuned
objective of each, the tuned "all"'s mean error after 2 s against the default's, saturation,
smoothness against the base's, the objective on the validation seeds against the tuned one,
and the seconds. `--noisy` adds wheel-speed noise (0.2 rad/s) to every scenario's plant, so
that the validation seeds draw other noise than the search's.

  tests/bench/tune_goals.py build/release/api/ddrive-sim [--noisy] [--robust] [--seeds 5]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

LAB = ["figure-8, lab robot", "forward-backward, lab robot", "sine path, lab robot",
       "fast line on the lab motors, 1 rad off, 5 % motor gain error"]


def tune_document(sim, noisy, robust, seed, method):
    suite = json.loads(subprocess.check_output([sim, "compare", "--print-suite"]))
    scenarios = [s for s in suite["scenarios"] if s["name"] in LAB]
    assert len(scenarios) == 4, [s["name"] for s in scenarios]
    if noisy:
        for s in scenarios:
            s["config"]["plant"]["wheel_speed_noise"] = 0.2
    base = next(v for v in suite["variants"] if v["name"].startswith("all"))["patch"]
    document = {"suite": {"scenarios": scenarios, "seeds": [1, 2]}, "base": base, "seed": seed,
                "validation_seeds": [11, 12, 13]}
    if robust:
        document["robust"] = {}
    if method == "random":
        document["search"] = {"global": "random", "local": "none"}
    return document


def run(sim, document):
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(document, f)
        path = f.name
    try:
        return json.loads(subprocess.check_output([sim, "tune", path]))
    finally:
        os.unlink(path)


def nominal(summary):
    return summary[0]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("sim")
    parser.add_argument("--noisy", action="store_true")
    parser.add_argument("--robust", action="store_true")
    parser.add_argument("--seeds", type=int, default=5)
    args = parser.parse_args()
    print(f"load average before: {os.getloadavg()[0]:.2f}", file=sys.stderr)
    print("| seed | tuner objective [mm] | random objective [mm] | tuner wins | mean error after 2 s "
          "tuned / default | saturated [%] | smoothness tuned / base | validation / tuned objective "
          "| tuner evaluations, seconds | random seconds |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    wins = 0
    for seed in range(1, args.seeds + 1):
        tuned = run(args.sim, tune_document(args.sim, args.noisy, args.robust, seed, "nlopt"))
        random = run(args.sim, tune_document(args.sim, args.noisy, args.robust, seed, "random"))
        best, base = nominal(tuned["best"]["summary"]), nominal(tuned["base"]["summary"])
        t_obj, r_obj = tuned["best"]["objective"], random["best"]["objective"]
        wins += t_obj < r_obj
        validation = tuned["validation"]["best"]["objective"] / t_obj
        print(f"| {seed} | {1e3 * t_obj:.2f} | {1e3 * r_obj:.2f} | {'yes' if t_obj < r_obj else 'no'} "
              f"| {1e3 * best['mean_error_after_2s']:.2f} / {1e3 * base['mean_error_after_2s']:.2f} = "
              f"{best['mean_error_after_2s'] / base['mean_error_after_2s']:.3f} "
              f"| {1e2 * best['saturated_fraction']:.2f} "
              f"| {best['smoothness'] / base['smoothness']:.2f} | {validation:.3f} "
              f"| {tuned['evaluations']}, {tuned['seconds']:.1f} | {random['seconds']:.1f} |")
        sys.stdout.flush()
        if seed == 1:
            print("patch (seed 1): " + json.dumps(tuned["best"]["patch"]), file=sys.stderr)
    print(f"\ntuner wins {wins} of {args.seeds}; load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
