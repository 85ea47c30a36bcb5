# Cost benchmark in YADE 2023.02a, run as `yade -j 1 -n -x cost.py` with the parameters in the
# JSON file named by $PEERS_PARAMS (written by ctests/peers/run_peers.py): one of magpile's
# committed steady piles (benches/data/pile_f0.txt; f = 0, YADE has no dipoles) evolves for
# nsteps steps with static.py's contact law (Hertz-Mindlin). Frozen grains are fixed spheres,
# the others move in the plane (blockedDOFs "zXY") with the pile's velocities and spins; left
# wall x = 0. No insertion, no removal: grains that roll off the end fall on. The timed part
# is O.run(nsteps, True) alone (after one untimed step that builds the collider's lists);
# writes "wall_s cpu_s steps bodies" to out.
import json
import math
import os
import time

p = json.load(open(os.environ["PEERS_PARAMS"]))
grain = O.materials.append(FrictMat(young=p["youngs"], poisson=p["poisson"], density=p["rho"],
                                    frictionAngle=math.atan(p["mup"])))
wallmat = O.materials.append(FrictMat(young=p["youngs"], poisson=p["poisson"], density=p["rho"],
                                      frictionAngle=math.atan(p["muw"])))
O.bodies.append(utils.wall(0.0, axis=0, material=wallmat))
spheres = 0
for line in open(p["pile"]):
    if line.startswith("#") or not line.strip():
        continue
    x, y, vx, vy, w, d, frozen = [float(t) for t in line.split()]
    b = utils.sphere((x, y, 0.0), 0.5 * d, material=grain, fixed=bool(frozen))
    i = O.bodies.append(b)
    if not frozen:
        s = O.bodies[i].state
        s.blockedDOFs = "zXY"
        s.vel = (vx, vy, 0.0)
        s.angVel = (0.0, 0.0, w)
    spheres += 1
fa = MatchMaker(matches=((grain, grain, math.atan(p["mup"])), (grain, wallmat, math.atan(p["muw"])),
                         (wallmat, wallmat, math.atan(p["muw"]))))
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()], verletDist=p["verlet_dist"]),
    InteractionLoop(
        [Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()],
        [Ip2_FrictMat_FrictMat_MindlinPhys(en=p["e"], es=p["e"], frictAngle=fa)],
        [Law2_ScGeom_MindlinPhys_Mindlin()],
    ),
    NewtonIntegrator(damping=0.0, gravity=(0, -p["g"], 0)),
]
O.dt = p["dt"]
O.run(1, True)
t0, c0 = time.time(), time.process_time()
O.run(p["nsteps"], True)
wall, cpu = time.time() - t0, time.process_time() - c0
with open(p["out"], "w") as f:
    f.write("%.6f %.6f %d %d\n" % (wall, cpu, p["nsteps"], spheres))
