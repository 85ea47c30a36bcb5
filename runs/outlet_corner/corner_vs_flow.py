"""Does the outlet corner's geometry predict a paper-length run's flow (B)?  A check across runs
of the reading of this folder's rebuilds: high-flow corners have their last two top grains (the
frozen grains sitting on the bottom, y > 0) 1.0-1.2 mean diameters apart.

For every set (a) run folder given (default: the finished runs of paper-k10-v3, paper-v3-kf and
exact-v3), `magpile flow --parts 1` gives flow (B) over the steady state and the frozen grains
within 3 D-bar of the bottom's end. A run's relative flow is its flow (B) over the mean of the
runs at its f; only f with at least two runs count. Printed: each run's gap between its last two
top grains and its relative flow, sorted by gap; the mean relative flow inside and outside the
band 1.0 <= gap <= 1.2 (fixed before this check, from the rebuilds) with a one-sided permutation
p-value (20000 shuffles of the relative flows, seed 1); the same without the two f = 6 seed-1
piles whose bases the rebuilds came from; and rank correlations of other corner features.

Usage: python3 runs/outlet_corner/corner_vs_flow.py [RUN_DIR...]
(MAGPILE names the binary; default target/release/magpile)."""
import glob, os, random, re, subprocess, sys
from collections import defaultdict

magpile = os.environ.get("MAGPILE", "target/release/magpile")
dirs = sys.argv[1:] or sorted(
    d for pat in ("runs/paper-k10-v3/f*_seta_*", "runs/paper-v3-kf/f*_seta_*", "runs/exact-v3/f*_seta_*")
    for d in glob.glob(pat) if os.path.exists(os.path.join(d, "summary.json")))
runs = []
for d in dirs:
    text = subprocess.run([magpile, "flow", "--parts", "1", d], check=True, capture_output=True, text=True).stdout
    f = float(re.search(r": f = (\S+),", text).group(1))
    flow_b = float(re.search(r"flow \(B\)[^:]*: (\d+(?:\.\d+)?) ±", text).group(1))
    grains = [tuple(map(float, m)) for m in re.findall(r"^\s+([-+]\d+\.\d+) ([-+]\d+\.\d+) (\d+\.\d+)$", text, re.M)]
    tops = sorted(x for x, y, _ in grains if y > 0)
    runs.append(dict(dir=d, f=f, flow=flow_b, gap=tops[-1] - tops[-2], last=tops[-1],
                     under=sum(1 for _, y, _ in grains if y < 0),
                     beyond=sum(1 for x, y, _ in grains if x > 0 and y < 0)))
by_f = defaultdict(list)
for r in runs:
    by_f[r["f"]].append(r["flow"])
sel = [r for r in runs if len(by_f[r["f"]]) > 1]
for r in sel:
    r["rel"] = r["flow"] / (sum(by_f[r["f"]]) / len(by_f[r["f"]]))
mean = lambda v: sum(v) / len(v)

print(f"{'gap/D':>6} {'rel. flow':>9} {'last top/D':>10}  run")
for r in sorted(sel, key=lambda r: r["gap"]):
    print(f"{r['gap']:6.2f} {r['rel']:9.3f} {r['last']:+10.2f}  {r['dir']}")

def band_test(rs, label):
    inside = [r["rel"] for r in rs if 1.0 <= r["gap"] <= 1.2]
    outside = [r["rel"] for r in rs if not 1.0 <= r["gap"] <= 1.2]
    diff = mean(inside) - mean(outside)
    rels, hits, rng = [r["rel"] for r in rs], 0, random.Random(1)
    for _ in range(20000):
        rng.shuffle(rels)
        hits += mean(rels[:len(inside)]) - mean(rels[len(inside):]) >= diff
    print(f"{label}: inside the band {len(inside)} runs, mean {mean(inside):.3f}; outside {len(outside)}, "
          f"mean {mean(outside):.3f}; difference {diff:+.3f}, one-sided permutation p = {hits / 20000:.4f}")

print()
band_test(sel, "all runs")
band_test([r for r in sel if not (r["f"] == 6 and r["dir"].endswith("seed1"))], "without the two f = 6 seed-1 piles")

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
for key, words in [("gap", "gap between the last two top grains"), ("last", "last top grain's x - L"),
                   ("under", "grains under the bottom's level"), ("beyond", "grains under the bottom's level beyond its end")]:
    a, b = ranks([r[key] for r in sel]), ranks([r["rel"] for r in sel])
    rho, hits, rng = pearson(a, b), 0, random.Random(1)
    for _ in range(20000):
        rng.shuffle(b)
        hits += abs(pearson(a, b)) >= abs(rho)
    print(f"Spearman rank correlation of the relative flow with the {words}: {rho:+.2f} (two-sided p = {hits / 20000:.3f})")
