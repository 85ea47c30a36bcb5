"""Where does the speed-up inside large avalanches come from?  From `outflow_kinematics` event
files (`step,id,dx_m,y_m,vx_m_per_s,vy_m_per_s`, one line per grain at the step it left), for
the avalanches of at least 10 grains (gap rule: 3000 steps): the share of an avalanche's inner
grains that leave in the first half of its duration (0.5 steady, 0.25 for N ∝ t²), the mean
speed |v| at the removal circle of its first and of its last third of grains, and the mean gap
between consecutive grains in each third (ms, at the file's time step of 5 µs). If the last
grains leave faster, grains speed up on their way (a longer run-up); if they leave closer
together at the same speed, more lanes open (more grains set moving). Errors: standard errors
over avalanches (each avalanche's third-means are one value).

Usage: python3 runs/outflow_kinematics/avalanche_speedup/speedup.py FILE.csv..."""
import math, sys

DT_S = 5e-6
GAP = 3000


def stats(values):
    n = len(values)
    m = sum(values) / n
    se = (sum((v - m) ** 2 for v in values) / (n - 1) / n) ** 0.5 if n > 1 else float("nan")
    return m, se


print("| file | avalanches | mean s | first-half share | |v| first third (m/s) | |v| last third (m/s) | gap first third (ms) | gap last third (ms) |")
print("|---|---|---|---|---|---|---|---|")
for path in sys.argv[1:]:
    rows = [l.split(",") for l in open(path).read().split("\n")[1:] if l.strip()]
    events = sorted((int(r[0]), math.hypot(float(r[4]), float(r[5]))) for r in rows)
    avalanches, current = [], [events[0]]
    for e in events[1:]:
        if e[0] - current[-1][0] < GAP:
            current.append(e)
        else:
            avalanches.append(current)
            current = [e]
    avalanches.append(current)  # the last may be cut by the end of the file: kept, like the first
    big = [a for a in avalanches if len(a) >= 10]
    share, v_first, v_last, g_first, g_last = [], [], [], [], []
    for a in big:
        t0, t1 = a[0][0], a[-1][0]
        inner = a[1:-1]
        share.append(sum(1.0 if 2 * t < t0 + t1 else 0.5 if 2 * t == t0 + t1 else 0.0
                         for t, _ in inner) / len(inner))
        k = len(a) // 3
        v_first.append(sum(v for _, v in a[:k]) / k)
        v_last.append(sum(v for _, v in a[-k:]) / k)
        g_first.append((a[k][0] - a[0][0]) / k * DT_S * 1e3)
        g_last.append((a[-1][0] - a[-1 - k][0]) / k * DT_S * 1e3)
    cells = [stats(v) for v in (share, v_first, v_last, g_first, g_last)]
    print(f"| {path.split('/')[-1]} | {len(big)} | {sum(len(a) for a in big) / len(big):.0f} | "
          + " | ".join(f"{m:.3f} ± {se:.3f}" for m, se in cells) + " |")
