"""Dipole forces and torques of one fixed configuration in LAMMPS (29Sep2021), set up as pile.py
sets up its f > 0 pile, compared grain by grain with Eq. (1) summed directly (numpy) and, if
given, with magpile's engine (examples/peer_forces.rs). A diagnostic of docs/peers.md
benchmark 4 (f = 6), not a reference generator:

    cargo run --release --example peer_forces -- STATE 6 > magpile_forces.txt
    LD_LIBRARY_PATH=<dir with liblammps.so> /usr/bin/python3 ctests/peers/lammps/forces.py \
        STATE [magpile_forces.txt]

STATE: "x y r [frozen]" lines (m, '#' lines skipped), e.g. reference/pile_a_lammps-gs-f6_final.txt;
without the fourth column a grain touching the sticky bottom (y - r <= 1 um, 0 <= x <= L) counts
as frozen (type 2, as in pile.py). f = 6, set (a)'s constants, moments p = S sqrt((mu0/4pi)/qqr2e)
with S = M pi d^3 / 6, pair lj/cut/dipole/cut with epsilon 0 and the cutoff 6.25 D, type 2-2
pairs excluded (as pile.py); one "run 0", every grain at rest, no contacts, no gravity.
(python3-lammps loads "liblammps.so", which only liblammps-dev provides: a directory with a link
to /usr/lib/x86_64-linux-gnu/liblammps.so.0 will do.)
"""

import math
import sys

import numpy as np
from lammps import lammps

D_MEAN = 0.8e-3
RC = 6.25 * D_MEAN
L_BOTTOM = 51.25 * D_MEAN
F_RATIO, RHO, G = 6.0, 7500.0, 9.8
QQR2E = 8.9876e9
MAG = math.sqrt(F_RATIO / 1e-7 * RHO * G * D_MEAN / math.pi)  # the paper's M(f), as pile.py

rows = [[float(t) for t in l.split()] for l in open(sys.argv[1])
        if l.strip() and not l.startswith("#")]
st = np.array([r[:4] if len(r) > 3 else r[:3] + [np.nan] for r in rows])
x, y, r = st[:, 0], st[:, 1], st[:, 2]
frozen = np.where(np.isnan(st[:, 3]), (y - r <= 1e-6) & (x >= 0) & (x <= L_BOTTOM), st[:, 3] != 0)
S = MAG * math.pi * (2 * r) ** 3 / 6  # A m^2
p = S * math.sqrt(1e-7 / QQR2E)  # LAMMPS's electric units

lmp = lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
lmp.commands_string(f"""
units           si
dimension       2
atom_style      hybrid sphere dipole
atom_modify     map yes sort 0 0.0
boundary        f f p
region          box block -0.001 {L_BOTTOM + RC + 0.005!r} -0.02 0.1 -0.001 0.001
create_box      2 box
neighbor        0.0002 bin
neigh_modify    delay 0 every 1 check yes exclude type 2 2
pair_style      lj/cut/dipole/cut 1e-6 {RC!r}
pair_coeff      * * 0.0 {D_MEAN!r}
timestep        5e-6
""")
for k in range(len(x)):
    lmp.command(f"create_atoms {2 if frozen[k] else 1} single {x[k]!r} {y[k]!r} 0.0")
    lmp.command(f"set atom {k + 1} diameter {2 * r[k]!r} mass {RHO * math.pi * (2 * r[k]) ** 3 / 6!r}")
    lmp.command(f"set atom {k + 1} charge 0.0 dipole 0.0 {p[k]!r} 0.0")
lmp.command("run 0")
n = lmp.extract_global("nlocal")
order = np.argsort(np.array(lmp.numpy.extract_atom("id")[:n]))
f_lmp = np.array(lmp.numpy.extract_atom("f")[:n, :2])[order]
t_lmp = np.array(lmp.numpy.extract_atom("torque")[:n, 2])[order]
lmp.close()

# Eq. (1) summed over every pair closer than the cutoff (force on j from i, d = x_j - x_i), and
# the torque pile.py subtracts: -3 qqr2e p_i p_j dx dy / r^5 on both grains (dx = x_i - x_j).
dx = x[None, :] - x[:, None]
dy = y[None, :] - y[:, None]
r2 = dx * dx + dy * dy
np.fill_diagonal(r2, np.inf)
inside = r2 < RC * RC
pre = np.where(inside, 3e-7 * S[:, None] * S[None, :] / r2 ** 2.5, 0.0)
a = pre * (1 - 5 * dy * dy / r2)
f_eq1 = np.column_stack([(a * dx).sum(0), ((a + 2 * pre) * dy).sum(0)])
tau = np.where(inside, -3 * QQR2E * p[:, None] * p[None, :] * dx * dy / r2 ** 2.5, 0.0).sum(0)

mob = ~frozen
scale = np.hypot(*f_eq1.T)
print(f"{len(x)} grains, {frozen.sum()} frozen; median |F| on a mobile grain {np.median(scale[mob]):.3e} N")


def compare(name, f):
    dev = np.hypot(*(f - f_eq1).T)
    print(f"{name:>8} vs Eq. (1), mobile grains: max |dF| {dev[mob].max():.3e} N, "
          f"max |dF|/|F| {(dev[mob] / scale[mob]).max():.3e}")


compare("lammps", f_lmp)
print(f"  lammps dipole torque vs pile.py's formula, mobile grains: max |dT| "
      f"{np.abs(t_lmp - tau)[mob].max():.3e} N m (max |T| {np.abs(tau[mob]).max():.3e} N m)")
if len(sys.argv) > 2:
    compare("magpile", np.loadtxt(sys.argv[2])[:, :2])
