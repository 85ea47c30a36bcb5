# A static pile in YADE 2023.02a, run as `yade -n -x static.py` with the parameters in the JSON
# file named by $PEERS_PARAMS (written by ctests/peers/run_peers.py): the grains of one committed
# initial configuration (reference/static_initial_<k>.txt; base = 1: fixed) fall from rest
# beside the wall x = 0 and settle under gravity. Contact law as collision.py (Hertz-Mindlin,
# with its tangential spring). Grains rolling off the base's end fall on (no box); they end with
# y < 0. Writes "id x y r vx vy" (id = line of the initial file, from 1) to out.
import json
import math
import os

p = json.load(open(os.environ["PEERS_PARAMS"]))
grain = O.materials.append(FrictMat(young=p["youngs"], poisson=p["poisson"], density=p["rho"],
                                    frictionAngle=math.atan(p["mup"])))
wallmat = O.materials.append(FrictMat(young=p["youngs"], poisson=p["poisson"], density=p["rho"],
                                      frictionAngle=math.atan(p["muw"])))
O.bodies.append(utils.wall(0.0, axis=0, material=wallmat))
ids = []
for line in open(p["initial"]):
    if line.startswith("#"):
        continue
    x, y, d, base = [float(t) for t in line.split()]
    b = utils.sphere((x, y, 0.0), 0.5 * d, material=grain, fixed=bool(base))
    i = O.bodies.append(b)
    if not base:
        O.bodies[i].state.blockedDOFs = "zXY"
    ids.append(i)
fa = MatchMaker(matches=((grain, grain, math.atan(p["mup"])), (grain, wallmat, math.atan(p["muw"])),
                         (wallmat, wallmat, math.atan(p["muw"]))))
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()], verletDist=0.1e-3),
    InteractionLoop(
        [Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()],
        [Ip2_FrictMat_FrictMat_MindlinPhys(en=p["e"], es=p["e"], frictAngle=fa)],
        [Law2_ScGeom_MindlinPhys_Mindlin()],
    ),
    NewtonIntegrator(damping=0.0, gravity=(0, -p["g"], 0)),
]
O.dt = p["dt"]
O.run(p["nsteps"], True)
with open(p["out"], "w") as f:
    f.write("ITEM: ATOMS id x y radius vx vy\n")
    for n, i in enumerate(ids, 1):
        s = O.bodies[i].state
        f.write("%d %.17g %.17g %.17g %.17g %.17g\n" % (n, s.pos[0], s.pos[1], O.bodies[i].shape.radius,
                                                          s.vel[0], s.vel[1]))
