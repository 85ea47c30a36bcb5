"""Where the grains of an avalanche come from, and when they set off.

Reads `outflow_kinematics --starts` files
(`step,id,start_step,start_dx_m,start_y_m,rested,go_step,go_dx_m,go_y_m`: one line per grain
removed, with the step it left, its last rest before that and the last moment it was slower
than 50 mm/s, dx from the bottom's right end) and groups the grains into avalanches by the paper's rule (consecutive
removals less than 3000 steps apart). For the avalanches of at least 10 grains it gives, as
mean ± standard error over the avalanches (each avalanche one value):

* s and the duration tau (first to last removal, ms);
* the travel time T = removal - start of its grains (mean over the avalanche, ms);
* the start spread: how long the avalanche took to set its grains moving, the time between its
  10 % and 90 % quantiles of start times (ms; quantiles, because a grain or two may have crept
  long before);
* the recruitment slope: the least-squares slope of start time against removal time inside
  the avalanche. 0 means every grain set off together and the later ones had farther to go
  (one cluster falling); 1 means each grain set off a fixed time before it left (the failure
  spreads through the pile while the avalanche flows);
* the start time by height: the least-squares slope of start time against start height inside
  the avalanche (ms per D; negative: the higher grains set off first);
* the source: where the grains were at rest, in mean diameters D = 0.8 mm (the runs' diameters
  are uniform in 0.7-0.9 mm): its height H (top start minus bottom start, + 1: the length of
  the paper's chains, N), its width W (the same horizontally: the paper's nu chains), how far
  back from the bottom's end it reaches, and its top above the bottom;
* the share of grains that had rested (the others were inserted and rolled straight through);
* the share that set off over the bottom's end or right of it (dx > -1 D), where a grain can
  fall straight down; for those, their travel time summed over the summed time of a free fall
  from rest at where they set off to where they are removed (1: they fell freely from there),
  and tau_ff, the duration the avalanche would have had if those grains had all set off at
  once and fallen freely (the latest free-fall time minus the earliest): the paper's falling
  cluster, with our removal rule; and tau / tau_ff, the mean over avalanches of their ratio.

It gives the table twice: from the rests and from the run-out starts. Below each table it fits, over the files with f >= 8 (from the file name `f<F>_...`), how the
means grow with f (weighted least squares of log mean on log f, weights from the standard
errors) and, over all their avalanches together, log tau and log s against log H. The
paper's picture of the correlated regime: clusters of chains of length N proportional to f
falling freely (tau^2 proportional to N) and narrow (s proportional to N).

Usage: python3 runs/outflow_kinematics/avalanche_sources/sources.py FILE_starts.csv..."""
import math, re, sys

DT_MS = 5e-3  # the runs' time step, 5 us, in ms
G = 9.8  # the runs' gravity, m/s^2
CUTOFF_D = 6.25  # removal: farther than 6.25 D from the bottom's right end, and below its level
GAP = 3000  # the paper's gap threshold, steps
D_M = 0.8e-3  # mean diameter (m)
MIN_SIZE = 10


def mean_se(values):
    n = len(values)
    m = sum(values) / n
    se = (sum((v - m) ** 2 for v in values) / (n - 1) / n) ** 0.5 if n > 1 else float("nan")
    return m, se


def quantile(sorted_values, q):
    """Linear interpolation between order statistics."""
    x = q * (len(sorted_values) - 1)
    i = int(math.floor(x))
    j = min(i + 1, len(sorted_values) - 1)
    return sorted_values[i] + (x - i) * (sorted_values[j] - sorted_values[i])


def slope(xs, ys, ws=None):
    """Least-squares slope and its error: with weights ws (1/variance of each y), the error
    from the weights alone, 1/sqrt(sum w (x - mean x)^2); without, from the scatter about the
    line."""
    n = len(xs)
    weighted = ws is not None
    ws = ws or [1.0] * n
    sw = sum(ws)
    mx = sum(w * x for w, x in zip(ws, xs)) / sw
    my = sum(w * y for w, y in zip(ws, ys)) / sw
    sxx = sum(w * (x - mx) ** 2 for w, x in zip(ws, xs))
    b = sum(w * (x - mx) * (y - my) for w, x, y in zip(ws, xs, ys)) / sxx
    if weighted:
        return b, 1 / sxx ** 0.5
    if n <= 2:
        return b, float("nan")
    resid = sum(w * (y - my - b * (x - mx)) ** 2 for w, x, y in zip(ws, xs, ys))
    return b, (resid / (n - 2) / sxx) ** 0.5


def avalanches(path):
    rows = [l.split(",") for l in open(path).read().split("\n")[1:] if l.strip()]
    grains = sorted((int(r[0]), int(r[2]), float(r[3]) / D_M, float(r[4]) / D_M, r[5] == "1",
                     int(r[6]), float(r[7]) / D_M, float(r[8]) / D_M) for r in rows)
    out, current = [], [grains[0]]
    for g in grains[1:]:
        if g[0] - current[-1][0] < GAP:
            current.append(g)
        else:
            out.append(current)
            current = [g]
    out.append(current)
    # The first and the last may be cut by the ends of the file: kept (they are two of dozens).
    return out


def free_fall_ms(dx_d, y_d):
    """The time (ms) a grain at rest at (dx, y) (in D, from the bottom's right end) takes to
    fall straight down until it is removed: below the bottom's level and farther than the
    cutoff from the end. Only for dx > -CUTOFF_D (else it would never reach the circle)."""
    depth = (CUTOFF_D ** 2 - min(dx_d, CUTOFF_D) ** 2) ** 0.5 if dx_d < CUTOFF_D else 0.0
    drop = max(y_d + depth, 0.0) * D_M
    return (2 * drop / G) ** 0.5 * 1e3


def describe(a, go):
    """The avalanche's numbers, from the grains' rests (go = False) or from the moments they
    were last slower than 50 mm/s (go = True)."""
    k = 5 if go else 1
    t = [g[0] for g in a]
    t0 = [g[k] for g in a]
    dxs = [g[k + 1] for g in a]
    ys = [g[k + 2] for g in a]
    s0 = sorted(t0)
    # Free fall from where each grain was (only over the bottom's end or right of it, dx > -1 D,
    # where a grain can fall straight down): its time against the measured travel, and the
    # avalanche's duration if its grains had all set off together and fallen freely.
    over = [(ti - si, free_fall_ms(x, y)) for ti, si, x, y in zip(t, t0, dxs, ys) if x > -1]
    ff = [f for _, f in over]
    d = {
        "s": len(a),
        "tau": (t[-1] - t[0]) * DT_MS,
        "travel": sum(ti - si for ti, si in zip(t, t0)) / len(a) * DT_MS,
        "spread": (quantile(s0, 0.9) - quantile(s0, 0.1)) * DT_MS,
        "recruit": slope(t, t0)[0] if t[-1] > t[0] else float("nan"),
        "by_height": (slope(ys, t0)[0] * DT_MS) if max(ys) > min(ys) else float("nan"),
        "H": max(ys) - min(ys) + 1,
        "W": max(dxs) - min(dxs) + 1,
        "back": -min(dxs),
        "top": max(ys),
        "rested": sum(g[4] for g in a) / len(a),
        "over": len(over) / len(a),
        "ff_ratio": (sum(tr for tr, _ in over) * DT_MS / sum(ff)) if over and sum(ff) > 0
        else float("nan"),
        "tau_ff": (max(ff) - min(ff)) if len(ff) >= 2 else float("nan"),
    }
    d["tau_ratio"] = d["tau"] / d["tau_ff"] if d["tau_ff"] > 0 else float("nan")
    return d


COLUMNS = [("s", "s", 0), ("tau", "τ (ms)", 1), ("travel", "travel time T (ms)", 1),
           ("spread", "start spread 10–90 % (ms)", 1), ("recruit", "recruitment slope", 2),
           ("by_height", "start time by height (ms per D)", 2),
           ("H", "source height H (D)", 1), ("W", "source width W (D)", 1),
           ("back", "reaches back (D)", 1), ("top", "top above bottom (D)", 1),
           ("rested", "had rested", 2), ("over", "set off over the end (dx > −1 D)", 2),
           ("ff_ratio", "their travel / free fall", 2),
           ("tau_ff", "τ if they fell together (ms)", 1), ("tau_ratio", "τ / that", 2)]


def report(paths, go):
    print("| file | avalanches ≥ %d | " % MIN_SIZE + " | ".join(c[1] for c in COLUMNS) + " |")
    print("|---" * (len(COLUMNS) + 2) + "|")
    per_file = []
    for path in paths:
        name = path.split("/")[-1].replace("_starts.csv", "")
        f = float(re.match(r"f([0-9.]+)_", name).group(1))
        big = [describe(a, go) for a in avalanches(path) if len(a) >= MIN_SIZE]
        cells = {k: mean_se([d[k] for d in big if not math.isnan(d[k])]) for k, _, _ in COLUMNS}
        per_file.append((f, big, cells))
        print(f"| {name} | {len(big)} | " + " | ".join(
            f"{cells[k][0]:.{p}f} ± {cells[k][1]:.{p}f}" for k, _, p in COLUMNS) + " |")
    high = [(f, big, cells) for f, big, cells in per_file if f >= 8]
    if len(high) < 2:
        return
    print()
    print(f"Growth with f over f = {', '.join(f'{f:g}' for f, _, _ in high)} "
          "(exponent a of mean ∝ f^a ± its error from the standard errors):")
    print()
    print("| quantity | a |")
    print("|---|---|")
    for k, label, _ in COLUMNS:
        if k in ("recruit", "by_height", "rested", "over", "ff_ratio", "tau_ratio") or any(not c[k][1] > 0 for _, _, c in high):
            continue
        xs = [math.log(f) for f, _, _ in high]
        ys = [math.log(c[k][0]) for _, _, c in high]
        ws = [(c[k][0] / c[k][1]) ** 2 for _, _, c in high]
        b, err = slope(xs, ys, ws)
        print(f"| {label} | {b:.2f} ± {err:.2f} |")
    pooled = [d for _, big, _ in high for d in big if d["tau"] > 0]
    print()
    print(f"Over the {len(pooled)} avalanches of these files together (each one point; slope ± "
          "its error from the scatter):")
    print()
    for what, key in (("log τ", "tau"), ("log s", "s")):
        b, e = slope([math.log(d["H"]) for d in pooled], [math.log(d[key]) for d in pooled])
        print(f"* {what} against log H: slope {b:.2f} ± {e:.2f}")
    b, e = slope([math.log(d["H"] * d["W"]) for d in pooled], [math.log(d["s"]) for d in pooled])
    print(f"* log s against log (H·W): slope {b:.2f} ± {e:.2f}")
    fell = [d for d in pooled if d["tau_ff"] > 0]
    b, e = slope([math.log(d["H"]) for d in fell], [math.log(d["tau_ff"]) for d in fell])
    print(f"* log τ_ff (τ if they fell together) against log H: slope {b:.2f} ± {e:.2f} "
          f"({len(fell)} avalanches)")


print("## From the grains' last rests (slower than 5 mm/s)")
print()
report(sys.argv[1:], go=False)
print()
print("## From the start of their run-out (last slower than 50 mm/s)")
print()
report(sys.argv[1:], go=True)
