#!/usr/bin/env python3
"""The wrong-model grid of control.model: on the standard suite's slow lab-robot scenarios (lag
0.25 s, latency 0.15 s), the "all" options unaware against "all + model" with the believed lag
and latency each at 0.7x, 1x and 1.3x of the truth (9 beliefs), 3 seeds; one ddrive-sim compare.
Prints a Markdown table of the mean error after 2 s (paths: also the RMS distance to the path
and the waypoints reached), the saturated share and whether any run diverged.

    tests/bench/model_grid.py build/release/api/ddrive-sim
"""
import csv
import io
import json
import subprocess
import sys

LAG, LATENCY = 0.25, 0.15
FACTORS = (0.7, 1.0, 1.3)


def main():
    sim = sys.argv[1] if len(sys.argv) > 1 else "build/release/api/ddrive-sim"
    suite = json.loads(subprocess.run([sim, "compare", "--print-suite"], check=True,
                                      capture_output=True, text=True).stdout)
    scenarios = [s for s in suite["scenarios"] if "lag 0.25 s" in s["name"]]
    unaware = next(v for v in suite["variants"] if v["name"].startswith("all:"))
    variants = [{"name": "unaware", "patch": unaware["patch"]}]
    for f_lag in FACTORS:
        for f_latency in FACTORS:
            patch = json.loads(json.dumps(unaware["patch"]))
            patch["control"] = {"model": {"motor_lag": round(f_lag * LAG, 6),
                                          "latency": round(f_latency * LATENCY, 6)}}
            variants.append({"name": f"lag {f_lag}x, latency {f_latency}x", "patch": patch})
    grid = {"scenarios": scenarios, "variants": variants, "seeds": suite["seeds"]}
    with open("/tmp/ddrive_model_grid.json", "w") as out:
        json.dump(grid, out)
    rows = subprocess.run([sim, "compare", "/tmp/ddrive_model_grid.json", "--csv", "/dev/stdout"],
                          check=True, capture_output=True, text=True).stdout
    table = {}
    for row in csv.DictReader(io.StringIO(rows[rows.index("scenario,"):])):
        table.setdefault((row["scenario"], row["variant"]), []).append(row)

    def mean(rs, field):
        values = [(float(r[field]), float(r["weight"])) for r in rs if r[field] != ""]
        return sum(v * w for v, w in values) / sum(w for _, w in values) if values else None

    print("| belief | " + " | ".join(s["name"].split(",")[0] for s in scenarios) + " | diverged |")
    print("|---" * (len(scenarios) + 2) + "|")
    for v in variants:
        cells = []
        diverged = 0
        for s in scenarios:
            rs = table[(s["name"], v["name"])]
            cell = f"{1000 * mean(rs, 'mean_error_after_2s'):.1f} mm"
            path = mean(rs, "path_deviation_rms")
            if path is not None:
                cell += f" (path {1000 * path:.1f} mm, {mean(rs, 'waypoints_reached'):.0f}/" \
                        f"{rs[0]['waypoint_count']})"
            sat = mean(rs, "saturated_fraction")
            if sat > 0.0:
                cell += f", {100 * sat:.0f} % sat."
            # Diverged: the error after 2 s above 1 m, or not finite.
            diverged += sum(1 for r in rs if not float(r["max_error"]) < 1.0)
            cells.append(cell)
        print(f"| {v['name']} | " + " | ".join(cells) + f" | {diverged} |")


if __name__ == "__main__":
    main()
