"""Writes the start piles of the frozen-base tests (each a folder with final.txt and config.txt):
exactbase, k10base (the frozen grains of two f = 6 runs' final snapshots), exactbase_k10lip and
k10base_exactlip (one base left of L - 3 D, the other's grains from there: the splice overlaps
no grains), k10base_nocorner (k10base without its right-most grain). Run from the repository
root: python3 runs/mode_vs_pile/make_bases.py"""
import os
import shutil

D = 0.0008  # mean diameter of set (a) (m)
L = 51.25 * D  # bottom length (m)
CUT = L - 3.0 * D
RUNS = {"exactbase": "runs/exact-v3/f6_seta_seed1", "k10base": "runs/paper-k10-v3/f6_seta_seed1"}
OUT = "runs/mode_vs_pile"


def frozen(run):
    """The frozen rows of a final snapshot, in the file's order."""
    with open(run + "/final.txt") as fh:
        return [l.split() for l in fh if not l.startswith("#") and l.split()[3] == "1"]


def by_x(rows):
    return sorted(rows, key=lambda r: float(r[0]))


def write(name, grains, header, config_from, renumber=True):
    """Writes grains as a final.txt; spliced bases are sorted by x and renumbered (ids 0..n-1), the
    plain bases keep their rows, ids and order as the run wrote them."""
    os.makedirs(f"{OUT}/{name}", exist_ok=True)
    with open(f"{OUT}/{name}/final.txt", "w") as fh:
        fh.write(f"# x y r frozen id (m, m, m, 0/1, id): {header}\n")
        for i, g in enumerate(by_x(grains) if renumber else grains):
            fh.write(f"{g[0]} {g[1]} {g[2]} 1 {i if renumber else g[4]}\n")
    shutil.copy(config_from + "/config.txt", f"{OUT}/{name}/config.txt")


base = {name: frozen(run) for name, run in RUNS.items()}
for name, run in RUNS.items():
    write(name, base[name], f"the frozen grains of {run}/final.txt", run, renumber=False)
for inner, lip in (("exactbase", "k10base"), ("k10base", "exactbase")):
    grains = [g for g in base[inner] if float(g[0]) < CUT] + [g for g in base[lip] if float(g[0]) >= CUT]
    name = f"{inner}_{lip.replace('base', '')}lip"
    write(name, grains, f"frozen grains of {inner} left of L - 3 D, of {lip} from there", RUNS[inner])
write("k10base_nocorner", by_x(base["k10base"])[:-1], "k10base without its right-most grain (the corner grain)", RUNS["k10base"])
