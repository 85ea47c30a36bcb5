"""Flow (B), Σ(s − 1)/Στ over avalanches of s ≥ 2 (the paper's gap of 3000 steps), in each third
of the steps an outflow_kinematics event file covers: does a pile's flow drift towards another
value when it is run in the other mode? Usage: python3 runs/mode_vs_pile/thirds.py FILE.csv[.gz]..."""
import csv, gzip, sys

for name in sys.argv[1:]:
    opener = gzip.open if name.endswith(".gz") else open
    with opener(name, "rt") as fh:
        steps = sorted(int(r["step"]) for r in csv.DictReader(fh))
    avalanches, cur = [], [steps[0]]
    for s in steps[1:]:
        if s - cur[-1] < 3000:
            cur.append(s)
        else:
            avalanches.append(cur)
            cur = [s]
    avalanches.append(cur)
    lo, hi = steps[0], steps[-1]
    width = (hi - lo) / 3
    flows = []
    for i in range(3):
        part = [a for a in avalanches if lo + i * width <= a[0] < lo + (i + 1) * width and len(a) >= 2]
        flows.append(sum(len(a) - 1 for a in part) / sum((a[-1] - a[0]) * 5e-6 for a in part))
    print(f"{name}: steps {lo}-{hi}, flow B by thirds: " + ", ".join(f"{f:.0f}" for f in flows))
