#!/usr/bin/env python3
"""Compare multiple-time-step runs with the exact one (issue #6).

    python3 runs/mts/compare.py [runs/mts] > runs/mts/comparison.md

Reads every */summary.json below the folder.

Table 1, run by run: the run with magnetic_refresh_interval 1 (k = 1) and the same seed is the
reference. For each statistic, |value(k) - value(1)| is compared with the combined error
sqrt(err(k)^2 + err(1)^2) of the two block-averaged means: a run passes when every difference
is below 2 combined errors (a two-sided 95 % band).

Table 2, over seeds: for each k with several seeds, the mean of each statistic, the seeds'
sample standard deviation (the run-to-run spread, which a single run's block-averaging error
should estimate), the mean of the quoted errors, and the standard error of the mean
(sd / sqrt(n)). k passes when the difference of its mean from the exact mean is below 2
combined standard errors for every statistic.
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
    # A "_prev-engine" run (the same model and seed, another engine's rounding) is an extra
    # exact realization for the spread, not the reference of its seed.
    ref = [r for r in runs if r["k"] == 1 and r["f"] == s["f"] and r["set"] == s["set"]
           and r["seed"] == s["seed"] and r["insertions"] == s["insertions"]
           and not r["name"].endswith("_prev-engine")]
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
    verdict = "reference" if s["k"] == 1 and ref and ref[0] is s else "exact" if s["k"] == 1 else ("yes" if passes and ref else
                                               ("no" if ref else "no reference"))
    print(f"| {s['name']} | {s['k']} | {s['insertions']} | {s['steady_state_reached']} | "
          f"{s['particles_mean']:.0f} | " + " | ".join(cells) +
          f" | {s['ns_per_particle_step']:.0f} | {s['wall_seconds']:.0f} | {verdict} |")

print()
by_k = {}
for s in runs:
    by_k.setdefault(s["k"], []).append(s)
exact = by_k.get(1, [])


def mean_sd(vals):
    n = len(vals)
    m = sum(vals) / n
    sd = math.sqrt(sum((v - m) ** 2 for v in vals) / (n - 1)) if n > 1 else float("nan")
    return m, sd


print("| k | seeds | " + " | ".join(f"{label}: mean ± s.e. (seed sd; mean quoted error) | Δ/σ"
                                    for label, _, _ in stats) + " | passes |")
print("|---:|---|" + "---:|---:|" * len(stats) + "---|")
for k in sorted(by_k):
    group = by_k[k]
    if len(group) < 2:
        continue
    cells, passes = [], True
    for _, key, err in stats:
        m, sd = mean_sd([s[key] for s in group])
        se = sd / math.sqrt(len(group))
        quoted = sum(s[err] for s in group) / len(group)
        cell = f"{m:.3g} ± {se:.2g} ({sd:.2g}; {quoted:.2g})"
        if k != 1 and len(exact) > 1:
            me, sde = mean_sd([s[key] for s in exact])
            z = abs(m - me) / math.hypot(se, sde / math.sqrt(len(exact)))
            passes &= z < 2.0
            cells += [cell, f"{z:.1f}"]
        else:
            cells += [cell, "—"]
    seeds = ",".join(str(s["seed"]) + ("'" if s["name"].endswith("_prev-engine") else "")
                     for s in group)
    verdict = "reference" if k == 1 else ("yes" if passes else "no")
    print(f"| {k} | {seeds} | " + " | ".join(cells) + f" | {verdict} |")
