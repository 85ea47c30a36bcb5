"""Writes the start piles of the outlet-corner tests (each a folder with final.txt and config.txt),
from the frozen bases of runs/mode_vs_pile/ (k10base: the low-flow f = 6 base; exactbase: the
high-flow one). Coordinates below are (x - L, y) in mean diameters D; y = 0 is the bottom.

* k10base_edgetop: k10base without its mid-height grain beyond the end (+0.45, -0.19), and with
  its last grain on top of the bottom moved from x - L = -0.27 to 0 (same height): the corner
  then ends like the high-flow bases, in a grain on top at the bottom's very end.
* k10base_notop: k10base without that top grain (-0.27, +0.51): the last top grain is then at
  -1.42, and the mid-height grain beyond the end stays.
* exactbase_notop: exactbase without its last top grain (+0.21, +0.43): the last top grain is
  then at -0.97, the grain under the bottom at -0.17 stays.
* k10base_exactlast2: k10base left of L - 2 D, exactbase from there (four grains: (-1.74, -0.50),
  (-0.97, +0.52), (-0.17, -0.46), (+0.21, +0.43)); the splice of runs/mode_vs_pile/ over 2 D
  instead of 3 (its k10base_exactlip).
* exactbase_nounder: exactbase without its two grains frozen under the bottom, (-1.74, -0.50)
  and (-0.17, -0.46).

Twenty-first session, the test of the reading "high-flow corners have their last two top grains
1.0-1.2 D apart":
* k10base_edgetop_close: k10base_edgetop with its second-last top grain moved from -1.42 to
  -1.10 (same height), 1.10 D before the last one at 0 (low-flow corner made "close").
* exactbase_wide: exactbase with its second-last top grain moved from -0.97 to -1.21 (same
  height), 1.42 D before the last one at +0.21, the gap of k10base_edgetop (high-flow corner made
  "wide").

A moved or spliced-in grain is checked not to overlap the grains of the other base (each base's
own grains overlap by their contact deformation, under 0.001 D). Run from the repository root:
python3 runs/outlet_corner/make_corners.py"""
import math
import os
import shutil

D = 0.0008  # mean diameter of set (a) (m)
L = 51.25 * D  # bottom length (m)
SRC = "runs/mode_vs_pile"
OUT = "runs/outlet_corner"


def read(base):
    with open(f"{SRC}/{base}/final.txt") as fh:
        return [[float(v) for v in l.split()[:3]] for l in fh if not l.startswith("#")]


def find(grains, dx, y):
    """The grain nearest (x - L, y) = (dx, y) D; it must lie within 0.02 D of it."""
    g = min(grains, key=lambda g: math.hypot((g[0] - L) / D - dx, g[1] / D - y))
    assert math.hypot((g[0] - L) / D - dx, g[1] / D - y) < 0.02, (dx, y, g)
    return g


def write(name, grains, header, base, placed=()):
    """Writes a base; the grains in `placed` (put there by hand or spliced in) must not overlap
    any of the others (among themselves they keep their own base's contacts)."""
    for a in placed:
        for b in grains:
            if all(b is not p for p in placed):
                gap = math.hypot(a[0] - b[0], a[1] - b[1]) - a[2] - b[2]
                assert gap >= 0.0, (name, a, b, gap / D)
    os.makedirs(f"{OUT}/{name}", exist_ok=True)
    with open(f"{OUT}/{name}/final.txt", "w") as fh:
        fh.write(f"# x y r frozen id (m, m, m, 0/1, id): {header}\n")
        for i, g in enumerate(sorted(grains)):
            fh.write(f"{g[0]!r} {g[1]!r} {g[2]!r} 1 {i}\n")
    shutil.copy(f"{SRC}/{base}/config.txt", f"{OUT}/{name}/config.txt")


k10 = read("k10base")
mid, top = find(k10, 0.45, -0.19), find(k10, -0.27, 0.51)
moved = [L, top[1], top[2]]
write("k10base_edgetop", [g for g in k10 if g is not mid and g is not top] + [moved],
      "k10base without (+0.45, -0.19) D, its top grain at -0.27 D moved to the bottom's end", "k10base", placed=[moved])
write("k10base_notop", [g for g in k10 if g is not top], "k10base without its top grain at (-0.27, +0.51) D", "k10base")
exact = read("exactbase")
etop = find(exact, 0.21, 0.43)
write("exactbase_notop", [g for g in exact if g is not etop], "exactbase without its top grain at (+0.21, +0.43) D", "exactbase")
k10_left = [g for g in k10 if g[0] < L - 2 * D]
exact_right = [g for g in exact if g[0] >= L - 2 * D]
write("k10base_exactlast2", k10_left + exact_right, "k10base left of L - 2 D, exactbase from there", "k10base",
      placed=exact_right)
under = [find(exact, -1.74, -0.50), find(exact, -0.17, -0.46)]
write("exactbase_nounder", [g for g in exact if all(g is not u for u in under)],
      "exactbase without its grains under the bottom at -1.74 and -0.17 D", "exactbase")
# The two tests below start from k10base_edgetop's grains and from exactbase.
edgetop = [moved] + [g for g in k10 if g is not mid and g is not top]
second = find(edgetop, -1.42, 0.48)
closer = [L - 1.10 * D, second[1], second[2]]
write("k10base_edgetop_close", [g for g in edgetop if g is not second] + [closer],
      "k10base_edgetop with its top grain at -1.42 D moved to -1.10 D", "k10base", placed=[closer])
esecond = find(exact, -0.97, 0.52)
wider = [etop[0] - 1.42 * D, esecond[1], esecond[2]]
write("exactbase_wide", [g for g in exact if g is not esecond] + [wider],
      "exactbase with its top grain at -0.97 D moved to -1.21 D", "exactbase", placed=[wider])
