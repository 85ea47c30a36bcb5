"""Does the outlet corner's geometry predict a paper-length run's flow (B)?  A check across runs
of the reading of this folder's rebuilds: high-flow corners have their last two top grains (the
frozen grains sitting on the bottom, y > 0) 1.0-1.2 mean diameters apart.

For every set (a) run folder given (default: the finished runs of paper-k10-v3, paper-v3-kf and
exact-v3), `magpile flow --parts 1` gives flow (B) over the steady state and the frozen grains
within 3 D-bar of the bottom's end (its --json output). A run's relative flow is its flow (B) over the mean of the
runs at its f; only f with at least two runs count. Printed: each run's gap between its last two
top grains and its relative flow, sorted by gap; the mean relative flow inside and outside the
band 1.0 <= gap <= 1.2 (fixed before this check, from the rebuilds) with a one-sided permutation
p-value (20000 shuffles of the relative flows among the runs of each f, seed 1; every p below is
of such shuffles); the same without the two f = 6 seed-1
piles whose bases the rebuilds came from; the same band test for the angle of repose and the
roughness relative to their f's mean (two-sided); their correlation with the relative flow; and
rank correlations of other corner features.

Usage: python3 runs/outlet_corner/corner_vs_flow.py [RUN_DIR...]
(MAGPILE names the binary; default target/release/magpile)."""
import glob, json, os, random, re, subprocess, sys
from collections import defaultdict

magpile = os.environ.get("MAGPILE", "target/release/magpile")
dirs = sys.argv[1:] or sorted(
    d for pat in ("runs/paper-k10-v3/f*_seta_*", "runs/paper-v3-kf/f*_seta_*", "runs/exact-v3/f*_seta_*")
    for d in glob.glob(pat) if os.path.exists(os.path.join(d, "summary.json")))
runs = []
for d in dirs:
    reading = json.loads(subprocess.run([magpile, "flow", "--json", "--parts", "1", d], check=True,
                                         capture_output=True, text=True).stdout)[0]
    f, flow_b = reading["f"], reading["flow_b_per_s"]
    grains = [tuple(g) for g in reading["corner_grains_d"]]
    tops = sorted(x for x, y, _ in grains if y > 0)
    summary = open(os.path.join(d, "summary.json")).read()
    value = lambda key: float(re.search(rf'"{key}": ([-0-9.e+]+)', summary).group(1))
    runs.append(dict(dir=d, f=f, flow=flow_b, gap=tops[-1] - tops[-2], last=tops[-1],
                     angle=value("angle_of_repose_deg"), roughness=value("roughness_d"),
                     under=sum(1 for _, y, _ in grains if y < 0),
                     beyond=sum(1 for x, y, _ in grains if x > 0 and y < 0)))
by_f = defaultdict(list)
for r in runs:
    by_f[r["f"]].append(r["flow"])
sel = [r for r in runs if len(by_f[r["f"]]) > 1]
mean = lambda v: sum(v) / len(v)
for r in sel:
    same_f = [q for q in sel if q["f"] == r["f"]]
    r["rel"] = r["flow"] / mean([q["flow"] for q in same_f])
    r["angle_excess"] = r["angle"] - mean([q["angle"] for q in same_f])
    r["rel_roughness"] = r["roughness"] / mean([q["roughness"] for q in same_f])

print(f"{'gap/D':>6} {'rel. flow':>9} {'last top/D':>10}  run")
for r in sorted(sel, key=lambda r: r["gap"]):
    print(f"{r['gap']:6.2f} {r['rel']:9.3f} {r['last']:+10.2f}  {r['dir']}")

def shuffle_within_f(values, rs, rng):
    """Permutes `values` (one per run of `rs`) among the runs of the same f only: the null
    hypothesis that at each f it is chance which run got which value. (Shuffling across f would
    treat the runs as 22 independent draws, but the relative values of one f share their mean:
    two runs at one f are mirror images about it.)"""
    out = list(values)
    for f in set(r["f"] for r in rs):
        idx = [i for i, r in enumerate(rs) if r["f"] == f]
        vals = [out[i] for i in idx]
        rng.shuffle(vals)
        for i, v in zip(idx, vals):
            out[i] = v
    return out


def band_test(rs, label, key="rel", one_sided=True):
    inside = [r[key] for r in rs if 1.0 <= r["gap"] <= 1.2]
    outside = [r[key] for r in rs if not 1.0 <= r["gap"] <= 1.2]
    diff = mean(inside) - mean(outside)
    band = [1.0 <= r["gap"] <= 1.2 for r in rs]
    hits, rng = 0, random.Random(1)
    for _ in range(20000):
        values = shuffle_within_f([r[key] for r in rs], rs, rng)
        d = mean([v for v, i in zip(values, band) if i]) - mean([v for v, i in zip(values, band) if not i])
        hits += d >= diff if one_sided else abs(d) >= abs(diff)
    print(f"{label}: inside the band {len(inside)} runs, mean {mean(inside):.3f}; outside {len(outside)}, "
          f"mean {mean(outside):.3f}; difference {diff:+.3f}, {'one' if one_sided else 'two'}-sided "
          f"permutation p = {hits / 20000:.4f}")

print()
band_test(sel, "relative flow, all runs")
band_test([r for r in sel if not (r["f"] == 6 and r["dir"].endswith("seed1"))],
          "relative flow, without the two f = 6 seed-1 piles")
band_test(sel, "angle minus its f's mean (deg)", "angle_excess", one_sided=False)
band_test(sel, "roughness over its f's mean", "rel_roughness", one_sided=False)

def ranks(v):
    order = sorted(range(len(v)), key=lambda i: v[i])
    out = [0.0] * len(v)
    i = 0
    while i < len(order):  # ties share their mean rank
        j = i
        while j + 1 < len(order) and v[order[j + 1]] == v[order[i]]:
            j += 1
        for k in range(i, j + 1):
            out[order[k]] = (i + j) / 2
        i = j + 1
    return out

def pearson(a, b):
    ma, mb = mean(a), mean(b)
    return sum((x - ma) * (y - mb) for x, y in zip(a, b)) / (
        sum((x - ma) ** 2 for x in a) * sum((y - mb) ** 2 for y in b)) ** 0.5

print()
for key, words in [("angle_excess", "angle minus its f's mean"), ("rel_roughness", "roughness over its f's mean")]:
    a, b = [r[key] for r in sel], [r["rel"] for r in sel]
    rho, hits, rng = pearson(a, b), 0, random.Random(1)
    for _ in range(20000):
        hits += abs(pearson(a, shuffle_within_f(b, sel, rng))) >= abs(rho)
    print(f"Pearson correlation of the relative flow with the {words}: {rho:+.2f} (two-sided permutation p = {hits / 20000:.4f})")
for key, words in [("gap", "gap between the last two top grains"), ("last", "last top grain's x - L"),
                   ("under", "grains under the bottom's level"), ("beyond", "grains under the bottom's level beyond its end")]:
    a, b = ranks([r[key] for r in sel]), ranks([r["rel"] for r in sel])
    rho, hits, rng = pearson(a, b), 0, random.Random(1)
    for _ in range(20000):
        hits += abs(pearson(a, shuffle_within_f(b, sel, rng))) >= abs(rho)
    print(f"Spearman rank correlation of the relative flow with the {words}: {rho:+.2f} (two-sided p = {hits / 20000:.3f})")
