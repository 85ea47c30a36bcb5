# Binary collision in YADE 2023.02a, run as `yade -n -x collision.py` with the parameters in the
# JSON file named by $PEERS_PARAMS (written by ctests/peers/run_peers.py): two equal spheres
# head-on, or one sphere into the wall x = 0. Hertz-Mindlin (Ip2_FrictMat_FrictMat_MindlinPhys
# with normal restitution en, Law2_ScGeom_MindlinPhys_Mindlin), which has a tangential spring
# the paper's model lacks. Motion kept in the plane z = 0 by blocking z and the x, y rotations.
# Writes one line per step: step x1 x2 vx1 vx2 vy1 omega_z1.
import json
import math
import os

p = json.load(open(os.environ["PEERS_PARAMS"]))
d, v, vt, dt = p["d"], p["v"], p["vt"], p["dt"]
grain = FrictMat(young=p["youngs"], poisson=p["poisson"], density=p["rho"],
                 frictionAngle=math.atan(p["mup"]), label="grain")
wallmat = FrictMat(young=p["youngs"], poisson=p["poisson"], density=p["rho"],
                   frictionAngle=math.atan(p["muw"]), label="wall")
gid = O.materials.append(grain)
wid = O.materials.append(wallmat)
gap = 2.5 * v * dt
ids = []
if p["wall"]:
    O.bodies.append(utils.wall(0.0, axis=0, material=wid))
    ids.append(O.bodies.append(utils.sphere((0.5 * d + gap, 0, 0), 0.5 * d, material=gid)))
    O.bodies[ids[0]].state.vel = Vector3(-v, vt, 0)
else:
    ids.append(O.bodies.append(utils.sphere((0, 0, 0), 0.5 * d, material=gid)))
    ids.append(O.bodies.append(utils.sphere((d + gap, 0, 0), 0.5 * d, material=gid)))
    O.bodies[ids[0]].state.vel = Vector3(0.5 * v, 0, 0)
    O.bodies[ids[1]].state.vel = Vector3(-0.5 * v, 0, 0)
for i in ids:
    O.bodies[i].state.blockedDOFs = "zXY"
# Friction per material pair (YADE would otherwise take the smaller angle for grain-wall).
fa = MatchMaker(matches=((gid, gid, math.atan(p["mup"])), (gid, wid, math.atan(p["muw"])),
                         (wid, wid, math.atan(p["muw"]))))
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()]),
    InteractionLoop(
        [Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()],
        [Ip2_FrictMat_FrictMat_MindlinPhys(en=p["e"], es=p["e"], frictAngle=fa)],
        [Law2_ScGeom_MindlinPhys_Mindlin()],
    ),
    NewtonIntegrator(damping=0.0, gravity=(0, 0, 0)),
]
O.dt = dt
with open(p["out"], "w") as f:
    for step in range(1, p["nsteps"] + 1):
        O.step()
        b1 = O.bodies[ids[0]].state
        x2 = O.bodies[ids[1]].state.pos[0] if len(ids) > 1 else 0.0
        vx2 = O.bodies[ids[1]].state.vel[0] if len(ids) > 1 else 0.0
        f.write("%d %.17g %.17g %.17g %.17g %.17g %.17g\n" % (
            step, b1.pos[0], x2, b1.vel[0], vx2, b1.vel[1], b1.angVel[2]))
