#!/usr/bin/env python3
"""Compare multiple-time-step runs with the exact one (issue #6).

    python3 runs/mts/compare.py [runs/mts] > runs/mts/comparison.md

Reads every */summary.json below the folder; the run with magnetic_refresh_interval 1 (k = 1)
is the reference. For each statistic, |value(k) - value(1)| is compared with the combined
error sqrt(err(k)^2 + err(1)^2) of the two block-averaged means: a run passes when every
difference is below 2 combined errors (a two-sided 95 % band; with three statistics per run,
one chance in seven that an exact-equivalent run fails one by chance).
"""
import json
import math
import os
import sys

folder = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))
runs = []
for name in sorted(os.listdir(folder)):
    p = os.path.join(folder, name, "summary.json")
    if os.path.isfile(p):
        with open(p) as f:
            s = json.load(f)
        s["name"] = name
        # The interval is in summary.json since it exists; else in config.txt.
        k = s.get("magnetic_refresh_interval")
        cfg = os.path.join(folder, name, "config.txt")
        if k is None and os.path.isfile(cfg):
            with open(cfg) as f:
                for line in f:
                    if line.startswith("magnetic_refresh_interval"):
                        k = int(line.split("=")[1])
        s["k"] = k or 1
        runs.append(s)
runs.sort(key=lambda s: (s["f"], s["set"], s["seed"], s["k"]))
stats = [
    ("angle of repose (deg)", "angle_of_repose_deg", "angle_of_repose_err_deg"),
    ("roughness (D)", "roughness_d", "roughness_err_d"),
    ("avalanche flow (1/s)", "avalanche_flow_per_s", "avalanche_flow_err_per_s"),
]
print("| run | k | insertions | steady | particles | " + " | ".join(
    f"{label} | Δ/σ" for label, _, _ in stats) + " | ns/particle-step (wall) | wall (s) | passes |")
print("|---|---:|---:|---|---:|" + "---:|---:|" * len(stats) + "---:|---:|---|")
for s in runs:
    ref = [r for r in runs if r["k"] == 1 and r["f"] == s["f"] and r["set"] == s["set"]
           and r["seed"] == s["seed"] and r["insertions"] == s["insertions"]]
    cells, passes = [], True
    for _, key, err in stats:
        v, e = s[key], s[err]
        cell = f"{v:.3g} ± {e:.2g}"
        if ref and s["k"] != 1:
            z = abs(v - ref[0][key]) / math.hypot(e, ref[0][err])
            passes &= z < 2.0
            cells += [cell, f"{z:.1f}"]
        else:
            cells += [cell, "—"]
    verdict = "reference" if s["k"] == 1 else ("yes" if passes and ref else
                                               ("no" if ref else "no reference"))
    print(f"| {s['name']} | {s['k']} | {s['insertions']} | {s['steady_state_reached']} | "
          f"{s['particles_mean']:.0f} | " + " | ".join(cells) +
          f" | {s['ns_per_particle_step']:.0f} | {s['wall_seconds']:.0f} | {verdict} |")
