# The paper's pile (set a: fired insertion, or set b: gentle insertion; f = 0) in YADE 2023.02a, run as
# `yade -j 1 -n -x pile.py` with the parameters in the JSON file named by $PEERS_PARAMS (written
# by ctests/peers/run_peers.py). Contact law as static.py (Hertz-Mindlin with its tangential
# spring, en = es = 0.86, friction per material pair); grains move in the plane z = 0
# (blockedDOFs "zXY"); left wall x = 0. What the paper's geometry needs beyond stock YADE is
# done here, as ctests/peers/lammps/pile.py does it for LAMMPS:
#
# * sticky bottom: the segment {0 <= x <= L, y = 0} is a thin fixed box with no contact functor
#   (Ig2 for Box-Sphere left out), so it never pushes, but the collider lists the grains whose
#   bounds reach it. A PyRunner after the integrator (every step) checks those: a mobile grain
#   whose distance to the segment is <= its radius is stopped (velocity and spin 0) and made
#   non-dynamic for good. It still pushes; frozen-frozen pairs are not collided.
# * fired insertion every `interval` steps: the diameters and offsets from the wall are drawn by
#   run_peers.py (Python's random.Random(seed), the stream LAMMPS's pile.py draws) and passed in
#   "draws", since the random state inside YADE scripts is not reproducible; centre one mean
#   diameter above the support height y* of its column, moving down at sqrt(v^2 - 2 g D).
# * gentle insertion (set b, "mode": "gentle"), as lammps/pile.py: the grain is laid at rest at
#   y* instead, and the insertion waits while the grain defining y* is not at rest (not frozen,
#   or touching nothing, or faster than "rest_speed"), re-checked every 10 steps (magpile: every
#   step); a late insertion keeps the fixed schedule. "Touching" is geometric, as in
#   lammps/pile.py: an overlap with another grain (mobile or frozen) or x < r (the left wall).
#   The speed is YADE's state.vel, which its leap-frog keeps at the half step t - dt/2 (LAMMPS:
#   v(t); magpile: its estimate of v(t)). The draws are the same list as in set (a): one per
#   insertion, whether it waited or not (lammps/pile.py draws the same way).
# * removal: grains out of the box (right of L, or under the bottom) farther than the cutoff
#   from (L, 0) are erased at each insertion (as pile.py; magpile: every step).
#
# Writes <out>_series.txt (step, grains in system, frozen, outflow total) after each insertion
# interval, <out>_final.txt (x y r) at the end and, in set b, <out>_postponed.txt (insertions
# that waited at least once, and the re-checks they waited, summed).
import json
import math
import os

p = json.load(open(os.environ["PEERS_PARAMS"]))
L = p["bottom_length"]
RC = p["cutoff"]
CLEAR = p["d_mean"]
GENTLE = p["mode"] == "gentle"
if p["mode"] not in ("fired", "gentle"):
    raise RuntimeError("mode must be fired or gentle, not %r" % p["mode"])
RECHECK = 10  # steps between re-checks of a postponed gentle insertion (as lammps/pile.py)
VY_FIRE = -math.sqrt(p["impact_speed"] ** 2 - 2 * p["g"] * CLEAR)

grain = O.materials.append(FrictMat(young=p["youngs"], poisson=p["poisson"], density=p["rho"],
                                    frictionAngle=math.atan(p["mup"])))
wallmat = O.materials.append(FrictMat(young=p["youngs"], poisson=p["poisson"], density=p["rho"],
                                      frictionAngle=math.atan(p["muw"])))
O.bodies.append(utils.wall(0.0, axis=0, material=wallmat))
H = 1e-5  # half thickness of the bottom box: y in [-2H, 0]
BOTTOM = O.bodies.append(utils.box((0.5 * L, -H, 0.0), (0.5 * L, H, H), fixed=True,
                                   material=wallmat))
fa = MatchMaker(matches=((grain, grain, math.atan(p["mup"])), (grain, wallmat, math.atan(p["muw"])),
                         (wallmat, wallmat, math.atan(p["muw"]))))
frozen = set()
mobile = set()


def sticky():
    for i in O.interactions.withBodyAll(BOTTOM):
        j = i.id2 if i.id1 == BOTTOM else i.id1
        if j not in mobile:
            continue
        b = O.bodies[j]
        x, y = b.state.pos[0], b.state.pos[1]
        ex = x if x < 0.0 else (x - L if x > L else 0.0)
        if math.hypot(ex, y) <= b.shape.radius:
            b.state.vel = (0.0, 0.0, 0.0)
            b.state.angVel = (0.0, 0.0, 0.0)
            b.dynamic = False
            mobile.discard(j)
            frozen.add(j)


O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb(), Bo1_Box_Aabb()],
                          verletDist=p["verlet_dist"]),
    InteractionLoop(
        [Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()],
        [Ip2_FrictMat_FrictMat_MindlinPhys(en=p["e"], es=p["e"], frictAngle=fa)],
        [Law2_ScGeom_MindlinPhys_Mindlin()],
    ),
    NewtonIntegrator(damping=0.0, gravity=(0, -p["g"], 0)),
    PyRunner(command="sticky()", iterPeriod=1),
]
O.dt = p["dt"]


def grains():
    return list(mobile | frozen)


def resting(j):
    """magpile's rule for the grain defining y* (lammps/pile.py's resting()): frozen, or
    touching something and not faster than the rest speed."""
    if j in frozen:
        return True
    b = O.bodies[j]
    v = b.state.vel
    if math.hypot(v[0], v[1]) > p["rest_speed"]:
        return False
    x, y, r = b.state.pos[0], b.state.pos[1], b.shape.radius
    if x < r:
        return True
    for i in grains():
        if i == j:
            continue
        c = O.bodies[i]
        if math.hypot(c.state.pos[0] - x, c.state.pos[1] - y) < c.shape.radius + r:
            return True
    return False


def insert(d, xn):
    """Inserts the drawn grain if it may enter now; returns whether it did (a fired grain
    always does)."""
    rad = 0.5 * d
    support = rad
    supporter = None
    for j in grains():
        b = O.bodies[j]
        reach = rad + b.shape.radius
        dx = xn - b.state.pos[0]
        if abs(dx) < reach:
            top = b.state.pos[1] + math.sqrt(max(reach * reach - dx * dx, 0.0))
            if top > support:
                support = top
                supporter = j
    support += 1e-9 * rad
    if GENTLE:
        if supporter is not None and not resting(supporter):
            return False
        yn, vy = support, 0.0
    else:
        yn, vy = support + CLEAR, VY_FIRE
    b = utils.sphere((xn, yn, 0.0), rad, material=grain)
    j = O.bodies.append(b)
    O.bodies[j].state.blockedDOFs = "zXY"
    O.bodies[j].state.vel = (0.0, vy, 0.0)
    mobile.add(j)
    return True


def remove_far():
    gone = 0
    for j in list(mobile):
        x, y = O.bodies[j].state.pos[0], O.bodies[j].state.pos[1]
        if (x > L or y < 0.0) and math.hypot(x - L, y) > RC:
            O.bodies.erase(j)
            mobile.discard(j)
            gone += 1
    return gone


outflow = 0
series = []
postponed = 0  # insertions that waited at least once
rechecks = 0  # re-checks waited, summed over the insertions
O.run(1, True)  # magpile inserts its first grain at the end of step 1
step = 1
for k, (d, xn) in enumerate(p["draws"][:p["insertions"]]):
    waited = False
    while not insert(d, xn):  # only a gentle insertion waits
        waited = True
        rechecks += 1
        for _ in range(RECHECK):  # O.step(), not O.run(RECHECK, True): that polls, ~40 ms a call
            O.step()
        step += RECHECK
    postponed += waited
    nxt = 1 + (k + 1) * p["interval"]
    O.run(max(nxt - step, 1), True)  # fired: always nxt - step = interval
    step = max(nxt, step + 1)
    outflow += remove_far()
    series.append((step, len(mobile) + len(frozen), len(frozen), outflow))
    if (k + 1) % 50 == 0:
        print("insertion %d: %d grains, %d frozen, outflow %d" % ((k + 1,) + series[-1][1:]),
              flush=True)

if GENTLE:
    print("postponed insertions: %d (%d re-checks of %d steps)" % (postponed, rechecks, RECHECK),
          flush=True)
    with open(p["out"] + "_postponed.txt", "w") as f:
        f.write("%d %d %d\n" % (postponed, rechecks, RECHECK))
with open(p["out"] + "_series.txt", "w") as f:
    for row in series:
        f.write("%d %d %d %d\n" % row)
with open(p["out"] + "_final.txt", "w") as f:
    for j in sorted(grains()):
        s = O.bodies[j].state
        f.write("%.17g %.17g %.17g\n" % (s.pos[0], s.pos[1], O.bodies[j].shape.radius))
