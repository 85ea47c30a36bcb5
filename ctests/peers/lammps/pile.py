"""The paper's pile at f = 0, set (a) or (b), in LAMMPS (29Sep2021) through its Python module.

Run by ctests/peers/run_peers.py with Debian's /usr/bin/python3 (python3-lammps) and the
parameters in the JSON file named by $PEERS_PARAMS. The contact law is collision.in's; what the
paper's geometry needs beyond stock LAMMPS is done here:

* sticky bottom: after every step (fix python/invoke end_of_step) a mobile grain that touches
  the segment {0 <= x <= L, y = 0} becomes type 2 and is stopped; type-2 grains get zero force
  and torque after every force evaluation (post_force) and never move again. They still push.
* fired insertion every 3000 steps, as magpile does it (src/insertion.rs): diameter the mean of
  4 uniform draws in [0.7, 0.9] mm, centre at x = d/2 + U[0, d] from the wall, one mean diameter
  above the support height y* of its column, moving down at sqrt(0.5^2 - 2 g D) so that it hits
  the pile at 0.5 m/s. Python's random.Random(seed) draws (a different stream than magpile's).
* gentle insertion (set b, "mode": "gentle"): the grain is laid at rest at y* instead, and the
  insertion waits while the grain defining y* is not at rest (not frozen, or touching nothing,
  or faster than 0.05 m/s), re-checked every 10 steps (magpile: every step; single-step runs
  cost ~1 ms each in LAMMPS, and a 50 us later laying changes nothing); a late insertion keeps
  the fixed schedule.
* removal: grains farther than the cutoff 6.25 D from (L, 0) on its right are deleted at each
  insertion (magpile: every step; such a grain has fallen past the edge and touches nothing).

Writes <out>_series.txt (step, grains in system, frozen, outflow total) at every insertion and
<out>_final.txt (x y r) at the end.
"""

import json
import math
import os
import random

import numpy as np
from lammps import lammps

P = json.load(open(os.environ["PEERS_PARAMS"]))
L_BOTTOM = P["bottom_length"]
RC = P["cutoff"]
D_MEAN = P["d_mean"]

lmp = lammps(cmdargs=["-log", P["log"], "-screen", "none", "-nocite"])
lmp.commands_string(f"""
units           si
dimension       2
atom_style      sphere
atom_modify     map yes
boundary        f f p
region          box block -0.001 {L_BOTTOM + RC + 0.005!r} -0.02 0.1 -0.001 0.001
create_box      2 box
comm_modify     vel yes
neighbor        0.0002 bin
neigh_modify    delay 0 every 1 check yes exclude type 2 2
thermo_modify   lost ignore
pair_style      granular
pair_coeff      * * hertz {P['kn']!r} {P['etap']!r} tangential linear_nohistory {P['xgt']!r} {P['mup']!r} damping viscoelastic limit_damping
fix             left all wall/gran granular hertz {P['kn']!r} {P['etaw']!r} tangential linear_nohistory {P['xgt']!r} {P['muw']!r} damping viscoelastic xplane 0.0 NULL
fix             grav all gravity {P['g']!r} vector 0 -1 0
fix             nve all nve/sphere
fix             plane all enforce2d
timestep        {P['dt']!r}
thermo          0
""")

_cache = {}


def _arrays(ptr):
    if "lmp" not in _cache:
        _cache["lmp"] = lammps(ptr=ptr)
    me = _cache["lmp"]
    n = me.extract_global("nlocal")
    get = me.numpy.extract_atom
    return n, get


def post_force(ptr, vflag):
    n, get = _arrays(ptr)
    if n == 0:
        return
    frozen = get("type")[:n] == 2
    get("f")[:n][frozen] = 0.0
    get("torque")[:n][frozen] = 0.0


def end_of_step(ptr):
    n, get = _arrays(ptr)
    if n == 0:
        return
    t = get("type")[:n]
    x = get("x")[:n]
    r = get("radius")[:n]
    ex = np.where(x[:, 0] < 0.0, x[:, 0], np.where(x[:, 0] > L_BOTTOM, x[:, 0] - L_BOTTOM, 0.0))
    touch = (t == 1) & (np.hypot(ex, x[:, 1]) <= r)
    t[touch] = 2
    frozen = t == 2
    get("v")[:n][frozen] = 0.0
    get("omega")[:n][frozen] = 0.0


import __main__  # noqa: E402

__main__.post_force = post_force
__main__.end_of_step = end_of_step
lmp.command("python post_force input 2 SELF 1 format pi exists")
lmp.command("python end_of_step input 1 SELF format p exists")
lmp.command("fix freeze_f all python/invoke 1 post_force post_force")
lmp.command("fix freeze_v all python/invoke 1 end_of_step end_of_step")

rnd = random.Random(P["seed"])
clear = D_MEAN
vy_fire = -math.sqrt(P["impact_speed"] ** 2 - 2 * P["g"] * clear)
outflow = 0
series = []


def state():
    n = lmp.extract_global("nlocal")
    if n == 0:
        return 0, np.zeros((0, 3)), np.zeros(0), np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    get = lmp.numpy.extract_atom
    return (n, np.array(get("x")[:n]), np.array(get("radius")[:n]), np.array(get("type")[:n]),
            np.array(get("id")[:n]))


def remove_far():
    global outflow
    n, x, r, t, ids = state()
    if n == 0:
        return
    far = (x[:, 0] > L_BOTTOM) & (np.hypot(x[:, 0] - L_BOTTOM, x[:, 1]) > RC)
    gone = ids[far]
    if len(gone):
        lmp.command("group gone id " + " ".join(str(int(i)) for i in gone))
        lmp.command("delete_atoms group gone compress no")
        lmp.command("group gone delete")
        outflow += len(gone)


def draw():
    d = sum(rnd.uniform(0.7e-3, 0.9e-3) for _ in range(4)) / 4
    return d, 0.5 * d + rnd.uniform(0.0, 1.0) * d


def resting(j, x, r, t, v):
    """magpile's rule for the grain defining y*: frozen, or touching something and slower than
    the rest speed."""
    if t[j] == 2:
        return True
    if math.hypot(v[j, 0], v[j, 1]) > P["rest_speed"]:
        return False
    if x[j, 0] < r[j]:
        return True
    dist = np.hypot(x[:, 0] - x[j, 0], x[:, 1] - x[j, 1])
    touching = dist < r + r[j]
    touching[j] = False
    return bool(touching.any())


def try_insert(d, xn):
    """Inserts the drawn grain if it may enter now; returns whether it did."""
    rad = 0.5 * d
    n, x, r, t, ids = state()
    support, supporter = rad, None
    if n:
        reach = rad + r
        dx = xn - x[:, 0]
        near = np.abs(dx) < reach
        if near.any():
            tops = np.where(near, x[:, 1] + np.sqrt(np.maximum(reach ** 2 - dx ** 2, 0.0)), -1.0)
            j = int(np.argmax(tops))
            if tops[j] > support:
                support, supporter = float(tops[j]), j
    support += 1e-9 * rad
    if P["mode"] == "gentle":
        if supporter is not None:
            v = np.array(lmp.numpy.extract_atom("v")[:n])
            if not resting(supporter, x, r, t, v):
                return False
        yn, vy = support, 0.0
    else:
        yn, vy = support + clear, vy_fire
    lmp.command(f"create_atoms 1 single {xn!r} {yn!r} 0.0")
    new = int(max(state()[4]))
    mass = P["rho"] * math.pi * d ** 3 / 6
    lmp.command(f"set atom {new} diameter {d!r}")
    lmp.command(f"set atom {new} mass {mass!r} vx 0.0 vy {vy!r} omega 0.0 0.0 0.0")
    return True


postponed = 0
step = 0
lmp.command("run 1 post no")  # magpile inserts its first grain at the end of step 1
step = 1
for k in range(P["insertions"]):
    due = 1 + k * P["interval"]
    d, xn = draw()
    waited = False
    while not try_insert(d, xn):
        waited = True
        lmp.command("run 10 pre no post no")
        step += 10
    postponed += waited
    nxt = 1 + (k + 1) * P["interval"]
    lmp.command(f"run {max(nxt - step, 1)} post no")
    step = max(nxt, step + 1)
    remove_far()
    n, x, r, t, ids = state()
    series.append((step, n, int(np.sum(t == 2)), outflow))
print("postponed insertions:", postponed)

with open(P["out"] + "_series.txt", "w") as f:
    for row in series:
        f.write("%d %d %d %d\n" % row)
n, x, r, t, ids = state()
with open(P["out"] + "_final.txt", "w") as f:
    for i in range(n):
        f.write("%.17g %.17g %.17g\n" % (x[i, 0], x[i, 1], r[i]))
lmp.close()
