"""The paper's pile, set (a) or (b), f = 0 or f > 0, in LAMMPS (29Sep2021) through its Python module.

Run by ctests/peers/run_peers.py with Debian's /usr/bin/python3 (python3-lammps) and the
parameters in the JSON file named by $PEERS_PARAMS. The contact law is collision.in's; what the
paper's geometry needs beyond stock LAMMPS is done here:

* sticky bottom: after every step (fix python/invoke end_of_step) a mobile grain that touches
  the segment {0 <= x <= L, y = 0} becomes type 2 and is stopped (velocity, spin, force and
  torque set to 0, so the next step's first half kick leaves it where it is); nve/sphere
  integrates only the dynamic group of type-1 grains, so a type-2 grain never moves again
  (post_force also zeroes its force and torque). They still push and, at f > 0, attract.
  (Before 2026-12-15 nve/sphere integrated every grain and only post_force zeroed the frozen
  ones; fix python/invoke has no setup hook, so the first half kick of every run, one per
  insertion, used the setup forces and moved each frozen grain by dt^2 F / 2m: ~1e-3 um per
  run under a loaded pile, a few um over 600 insertions, as large as the contact overlaps at
  the base. The f = 0 references were made before this change and re-made after it the same
  day; docs/peers.md, benchmark 4.)
* fired insertion every 3000 steps, as magpile does it (src/insertion.rs): diameter the mean of
  4 uniform draws in [0.7, 0.9] mm, centre at x = d/2 + U[0, d] from the wall, one mean diameter
  above the support height y* of its column, moving down at sqrt(0.5^2 - 2 g D) so that it hits
  the pile at 0.5 m/s. Python's random.Random(seed) draws (a different stream than magpile's).
* gentle insertion (set b, "mode": "gentle"): the grain is laid at rest at y* instead, and the
  insertion waits while the grain defining y* is not at rest (not frozen, or touching nothing,
  or faster than 0.05 m/s), re-checked every 10 steps (magpile: every step; single-step runs
  cost ~1 ms each in LAMMPS, and a 50 us later laying changes nothing); a late insertion keeps
  the fixed schedule.
* removal: grains out of the box (right of L, or under the bottom) farther than the cutoff
  6.25 D from (L, 0) are deleted at each insertion (magpile: every step; such a grain has
  fallen past the edge and touches nothing), or every "removal_every" steps if the parameters
  give it (fewer than "interval": the run between insertions is cut into pieces, each starting
  with LAMMPS's setup only after a deletion, see run()). Each deletion is recorded as (step, grains deleted) in <out>_outflow.txt,
  the outflow events for the avalanche statistics: with removal_every = 100 their times are
  those of the events within 100 steps (0.5 ms), against the 3000-step (15 ms) gap of the
  paper's avalanche definition.
* dipoles (f > 0, "f" in the parameters): atom_style hybrid sphere dipole, pair_style
  hybrid/overlay granular lj/cut/dipole/cut with the LJ branch cut off at 1 um (never
  evaluated) and the dipoles at the cutoff 6.25 D; moments vertical and fixed (nve/sphere
  without update dipole), p = S sqrt((mu0/4pi)/qqr2e) with S = M pi d^3 / 6 and the paper's
  M(f), as in dipoles.in. LAMMPS's dipole pair style also applies the torque p_i x E_j, which
  the paper's model lacks; for vertical moments its z component on both grains of a pair is
  -3 qqr2e p_i p_j dx dy / r^5 (dx, dy = x_i - x_j; the LAMMPS torques of benchmark 5,
  reference/dipoles_lammps.txt, agree with it to rounding), and post_force subtracts exactly
  that sum every step, so the torque left is the contacts' alone. The pairs come from this
  script's own Verlet list (scipy's cKDTree, reach cutoff + 1 mm, rebuilt when a grain has
  moved 0.5 mm or the grains changed; atom sorting is off so local indices stay put). After
  each insertion the largest dipole torque removed, the largest torque left on a mobile grain
  touching nothing and the spin of the new grain after its first half step (both rounding, if
  the removal is right) are recorded: <out>_torque.txt. fix python/invoke has no setup hook, so
  the half kick of a run's first step uses setup forces with the dipole torque still in: run()
  computes that torque before each run and post_force takes its half kick back out of omega.

Writes <out>_series.txt (step, grains in system, frozen, outflow total) at every insertion,
<out>_outflow.txt (step, grains deleted) at every deletion and <out>_final.txt (x y r) at the end.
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
F_RATIO = float(P.get("f", 0.0))
DIPOLES = F_RATIO > 0.0
QQR2E = 8.9876e9  # LAMMPS's 1/(4 pi eps0) in units si (checked against extract_global below)
DIPOLE_SKIN = 1.0e-3  # reach of this script's own pair list beyond the cutoff

GRANULAR = (f"hertz {P['kn']!r} {P['etap']!r} tangential linear_nohistory {P['xgt']!r} "
            f"{P['mup']!r} damping viscoelastic limit_damping")
if DIPOLES:
    PAIR = (f"pair_style hybrid/overlay granular lj/cut/dipole/cut 1e-6 {RC!r}\n"
            f"pair_coeff * * granular {GRANULAR}\npair_coeff * * lj/cut/dipole/cut 0.0 {D_MEAN!r}")
    MAG = math.sqrt(F_RATIO / 1e-7 * P["rho"] * P["g"] * D_MEAN / math.pi)  # the paper's M(f)
else:
    PAIR = f"pair_style granular\npair_coeff * * {GRANULAR}"

lmp = lammps(cmdargs=["-log", P["log"], "-screen", "none", "-nocite"])
lmp.commands_string(f"""
units           si
dimension       2
atom_style      {"hybrid sphere dipole" if DIPOLES else "sphere"}
atom_modify     map yes{" sort 0 0.0" if DIPOLES else ""}
boundary        f f p
region          box block -0.001 {L_BOTTOM + RC + 0.005!r} -0.02 0.1 -0.001 0.001
create_box      2 box
comm_modify     vel yes
neighbor        0.0002 bin
neigh_modify    delay 0 every 1 check yes exclude type 2 2
thermo_modify   lost ignore
{PAIR}
fix             left all wall/gran granular hertz {P['kn']!r} {P['etaw']!r} tangential linear_nohistory {P['xgt']!r} {P['muw']!r} damping viscoelastic xplane 0.0 NULL
fix             grav all gravity {P['g']!r} vector 0 -1 0
variable        mobile atom "type == 1"
group           mobile dynamic all var mobile
fix             nve mobile nve/sphere
fix             plane all enforce2d
timestep        {P['dt']!r}
thermo          0
""")

if DIPOLES and abs(lmp.extract_global("qqr2e") - QQR2E) > 1e-9 * QQR2E:
    raise RuntimeError("this LAMMPS's qqr2e is %r, not %r" % (lmp.extract_global("qqr2e"), QQR2E))

_cache = {}


def _arrays(ptr):
    if "lmp" not in _cache:
        _cache["lmp"] = lammps(ptr=ptr)
    me = _cache["lmp"]
    n = me.extract_global("nlocal")
    get = me.numpy.extract_atom
    return n, get


class DipolePairs:
    """This script's Verlet list of grain pairs within RC + DIPOLE_SKIN, for the torque removal:
    local indices i, j and c = 3 qqr2e p_i p_j per pair."""

    def __init__(self):
        self.ids = None
        self.check = False  # set at insertions: record the residual torque of free grains
        self.residual, self.removed, self.spin = [], [], []
        self.pending = None  # dipole torques of the forces a run's setup computes (see run())

    def build(self, x, ids, mu):
        from scipy.spatial import cKDTree

        pairs = cKDTree(x).query_pairs(RC + DIPOLE_SKIN, output_type="ndarray")
        self.i, self.j = pairs[:, 0].copy(), pairs[:, 1].copy()
        self.c = 3.0 * QQR2E * mu[self.i] * mu[self.j]
        self.x_ref, self.ids = x.copy(), ids.copy()

    def torque(self, x, ids, mu):
        """z torque that lj/cut/dipole/cut put on each grain (vertical moments)."""
        n = len(ids)
        if (self.ids is None or len(self.ids) != n or not np.array_equal(self.ids, ids)
                or np.max(np.sum((x - self.x_ref) ** 2, axis=1)) > (0.5 * DIPOLE_SKIN) ** 2):
            self.build(x, ids, mu)
        if len(self.i) == 0:
            return np.zeros(n)
        dx = x[self.i, 0] - x[self.j, 0]
        dy = x[self.i, 1] - x[self.j, 1]
        r2 = dx * dx + dy * dy
        inside = r2 < RC * RC
        t = np.where(inside, -self.c * dx * dy / (r2 * r2 * np.sqrt(r2)), 0.0)
        return np.bincount(self.i, t, n) + np.bincount(self.j, t, n)

    def free(self, x, r, n):
        """Mobile-or-not grains touching no other grain and not the wall."""
        touching = np.zeros(n, dtype=bool)
        if len(self.i):
            d = np.hypot(x[self.i, 0] - x[self.j, 0], x[self.i, 1] - x[self.j, 1])
            hit = d < r[self.i] + r[self.j]
            touching[self.i[hit]] = True
            touching[self.j[hit]] = True
        return ~touching & (x[:, 0] >= r)


PAIRS = DipolePairs()


def moments(get, n):
    """The moments' y components. The shape must be given: in 2-D this python3-lammps returns
    "mu" (4 doubles per atom) as an n x 2 array with a 2-double row stride, i.e. wrong rows."""
    return np.array(get("mu", nelem=n, dim=4)[:, 1])


def post_force(ptr, vflag):
    n, get = _arrays(ptr)
    if n == 0:
        return
    frozen = get("type")[:n] == 2
    if DIPOLES:
        x = np.array(get("x")[:n, :2])
        ids = np.array(get("id")[:n])
        mu = moments(get, n)
        tau = PAIRS.torque(x, ids, mu)
        torque = get("torque")[:n]
        torque[:, 2] -= tau
        if PAIRS.pending is not None:
            # first step of a run: its initial half kick used the forces of the run's setup,
            # which fix python/invoke does not see (no setup hook): take that dipole half kick
            # dt/2 * tau / (0.4 m r^2) back out of omega (nve/sphere's inertia, linear in tau)
            tau0, ids0 = PAIRS.pending
            PAIRS.pending = None
            if not np.array_equal(ids0, ids):
                raise RuntimeError("local atom order changed inside a run")
            r = get("radius")[:n]
            kick = 0.5 * P["dt"] * tau0 / (0.4 * get("rmass")[:n] * r * r)
            get("omega")[:n, 2] -= np.where(frozen, 0.0, kick)  # frozen: not integrated
        if PAIRS.check:
            PAIRS.check = False
            free = PAIRS.free(x, np.array(get("radius")[:n]), n) & ~frozen
            PAIRS.removed.append(float(np.max(np.abs(tau))))
            PAIRS.residual.append(float(np.max(np.abs(torque[free, 2]))) if free.any() else 0.0)
            newest = int(np.argmax(ids))  # inserted at rest without spin just before this run
            if free[newest]:
                PAIRS.spin.append(abs(float(get("omega")[newest, 2])))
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
    # the next step's first half kick uses these (a grain frozen now was not zeroed in this
    # step's post_force); later steps skip frozen grains (nve/sphere on group mobile)
    get("f")[:n][frozen] = 0.0
    get("torque")[:n][frozen] = 0.0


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
outflow_events = []
series = []
ATOMS_CHANGED = True  # grains added or deleted since the last run (see run())
REMOVAL_EVERY = int(P.get("removal_every", P["interval"]))
if not 1 <= REMOVAL_EVERY <= P["interval"]:
    raise SystemExit("removal_every must be 1 to interval (%d), got %d" % (P["interval"], REMOVAL_EVERY))


def state():
    n = lmp.extract_global("nlocal")
    if n == 0:
        return 0, np.zeros((0, 3)), np.zeros(0), np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    get = lmp.numpy.extract_atom
    return (n, np.array(get("x")[:n]), np.array(get("radius")[:n]), np.array(get("type")[:n]),
            np.array(get("id")[:n]))


def remove_far(step):
    """Deletes the grains that have left (see the removal above) at `step`."""
    global outflow, ATOMS_CHANGED
    n, x, r, t, ids = state()
    if n == 0:
        return False
    out = (x[:, 0] > L_BOTTOM) | (x[:, 1] < 0.0)
    far = out & (np.hypot(x[:, 0] - L_BOTTOM, x[:, 1]) > RC)
    gone = ids[far]
    if len(gone):
        lmp.command("group gone id " + " ".join(str(int(i)) for i in gone))
        lmp.command("delete_atoms group gone compress no")
        lmp.command("group gone delete")
        outflow += len(gone)
        outflow_events.append((step, len(gone)))
        ATOMS_CHANGED = True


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
    global ATOMS_CHANGED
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
    ATOMS_CHANGED = True
    lmp.command(f"create_atoms 1 single {xn!r} {yn!r} 0.0")
    new = int(max(state()[4]))
    mass = P["rho"] * math.pi * d ** 3 / 6
    lmp.command(f"set atom {new} diameter {d!r}")
    lmp.command(f"set atom {new} mass {mass!r} vx 0.0 vy {vy!r} omega 0.0 0.0 0.0")
    if DIPOLES:
        p = MAG * math.pi * d ** 3 / 6 * math.sqrt(1e-7 / QQR2E)
        lmp.command(f"set atom {new} charge 0.0 dipole 0.0 {p!r} 0.0")
    return True


def run(steps):
    """Runs `steps` steps ("post no"). After a grain was added or deleted (ATOMS_CHANGED), and
    before the first run, LAMMPS's setup first rebuilds the neighbor lists and recomputes the
    forces, and the dipole torque of those forces is noted for post_force to take back (see
    post_force). Otherwise the run continues the last ("pre no": LAMMPS's run page, the old
    neighbor list and forces stay valid when nothing changed), with the forces of the last
    step, from which post_force already took the torque. (Before 2026-12-17 the 10-step waits of
    the gentle insertion always ran "pre no", also right after a deletion, whose neighbor list
    LAMMPS then did not rebuild.)"""
    global ATOMS_CHANGED
    setup = ATOMS_CHANGED
    ATOMS_CHANGED = False
    if DIPOLES and setup:
        n, x, r, t, ids = state()
        if n:
            mu = moments(lmp.numpy.extract_atom, n)
            PAIRS.pending = (PAIRS.torque(np.array(x[:, :2]), ids, mu), ids)
    lmp.command(f"run {steps} {'' if setup else 'pre no '}post no")


postponed = 0
step = 0
run(1)  # magpile inserts its first grain at the end of step 1
step = 1
for k in range(P["insertions"]):
    due = 1 + k * P["interval"]
    d, xn = draw()
    waited = False
    while not try_insert(d, xn):
        waited = True
        run(10)
        step += 10
    postponed += waited
    # to the next insertion (at least one step), in pieces of REMOVAL_EVERY steps: with the
    # default (the interval) one piece, as before removal_every existed
    target = max(1 + (k + 1) * P["interval"], step + 1)
    PAIRS.check = DIPOLES  # the next force evaluation records the residual torque
    while step < target:
        piece = min(REMOVAL_EVERY, target - step)
        run(piece)
        step += piece
        remove_far(step)
    n, x, r, t, ids = state()
    series.append((step, n, int(np.sum(t == 2)), outflow))
print("postponed insertions:", postponed)
if DIPOLES:
    print("max dipole torque removed: %.6e N m" % max(PAIRS.removed))
    print("max torque left on a grain touching nothing: %.6e N m" % max(PAIRS.residual))
    print("max spin of a new grain after its first half step: %.6e rad/s (%d grains)"
          % (max(PAIRS.spin, default=0.0), len(PAIRS.spin)))
    with open(P["out"] + "_torque.txt", "w") as f:
        f.write("%.17g %.17g %.17g %d\n" % (max(PAIRS.removed), max(PAIRS.residual),
                                            max(PAIRS.spin, default=0.0), len(PAIRS.spin)))

with open(P["out"] + "_series.txt", "w") as f:
    for row in series:
        f.write("%d %d %d %d\n" % row)
with open(P["out"] + "_outflow.txt", "w") as f:
    for row in outflow_events:
        f.write("%d %d\n" % row)
n, x, r, t, ids = state()
with open(P["out"] + "_final.txt", "w") as f:
    for i in range(n):
        f.write("%.17g %.17g %.17g\n" % (x[i, 0], x[i, 1], r[i]))
lmp.close()
