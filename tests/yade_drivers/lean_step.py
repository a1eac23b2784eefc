"""Short impacts on a small random channel, once with the scenes' lean step (the plugin's
normal-only geometry, SphereNewtonIntegrator) and once with YADE's own (Ig2_*_ScGeom,
NewtonIntegrator), from the same start; every body's and contact's numbers go to a JSON file.

    bin/yade -n -x tests/yade_drivers/lean_step.py OUT.json

Cases: brake (an undamped impact); hertz_damped (the elastic switch with the relaxation's damping,
gravity, and a spin on granules whose rotations are blocked, which both integrators still turn);
brake_free_spin (rotation about z free, as the free_rotations option); brake_not_hertzian (the box
functors' hertzian flag off). Also the geometry of single contacts (geometries): a sphere against a
box, turned or not, near a face, an edge, a corner and with its centre inside, and two spheres.
tests/test_lean_step.py compares the two steps bitwise.
"""

import json
import sys

import numpy as np
from yade import wrapper

from contact_law import Material
from yade_scripts import scene
from yade_scripts.laws import brake_law, geometry_functors, run_checked
from yade_scripts.packing import Packing

O = wrapper.Omega()
CASES = {"brake": dict(elastic=False),
         "hertz_damped": dict(elastic=True, damping=0.7, gravity=(0, -9.81, 0), spin=5.0),  # a spin the DOFs block
         "brake_free_spin": dict(elastic=False, blocked="zXY", spin=40.0),
         "brake_not_hertzian": dict(elastic=False, hertzian=False)}


def small_packing(seed=3, n=120, width=0.25, length=0.75):
    """Granules placed at random without overlap (radii 0.01 and 0.02 m): loose, so the impact
    makes contacts, separates some and leaves potential interactions of the collider (area
    fraction 0.50)."""
    rng = np.random.default_rng(seed)
    radii = np.where(np.arange(n) < n // 2, 0.02, 0.01)
    xy = np.zeros((n, 2))
    for i, r in enumerate(radii):
        while True:
            p = rng.uniform([r, r], [length - r, width - r])
            if i == 0 or np.all(np.hypot(*(xy[:i] - p).T) >= radii[:i] + r):
                xy[i] = p
                break
    return Packing(xy, radii, 0.0, length, width)


def shake(piston_speed=20.0, dt=2e-6):
    """Random in-plane velocities of up to 3 m/s for the granules (contacts made and broken), the
    piston moving at piston_speed, the step dt."""
    velocities = np.random.default_rng(7).uniform(-3.0, 3.0, (len(O.bodies), 2))
    for body in O.bodies:
        if body.id >= scene.FIRST_GRANULE:
            body.state.vel = (*velocities[body.id], 0)
    O.bodies[scene.LEFT].state.vel = (piston_speed, 0, 0)
    O.dt = dt


def impact(case, step):
    options = CASES[case]
    scene.build(small_packing(), Material.brass260(), elastic=options["elastic"], damping=options.get("damping", 0.0))
    loop = next(e for e in O.engines if isinstance(e, wrapper.InteractionLoop))
    hertzian = options.get("hertzian", True)
    loop.geomDispatcher.functors = geometry_functors(hertzian_walls=hertzian, shear=(step == "yade"))
    if step == "yade":  # YADE's own integrator with the same settings, before any step
        O.engines = [wrapper.NewtonIntegrator(damping=e.damping, gravity=e.gravity, label="newton")
                     if isinstance(e, wrapper.NewtonIntegrator) else e for e in O.engines]
    scene.newton().gravity = options.get("gravity", (0, 0, 0))
    velocities = np.random.default_rng(7).uniform(-3.0, 3.0, (len(O.bodies), 2))  # contacts made and broken
    for body in O.bodies:
        if body.id >= scene.FIRST_GRANULE:
            body.state.blockedDOFs = options.get("blocked", "zXYZ")
            body.state.vel = (*velocities[body.id], 0)
            body.state.angVel = (0, 0, options.get("spin", 0.0))
    O.bodies[scene.LEFT].state.vel = (20.0, 0, 0)
    O.dt = 2e-6
    contacts_seen = set()
    for _ in range(10):
        run_checked(300)
        contacts_seen |= {(i.id1, i.id2) for i in O.interactions if i.isReal}
    bodies = [b.state for b in O.bodies]
    law = brake_law()
    return {"type": type(scene.newton()).__name__, "functors": [type(f).__name__ for f in loop.geomDispatcher.functors],
            "pos": [list(s.pos) for s in bodies], "vel": [list(s.vel) for s in bodies],
            "ori": [list(s.ori) for s in bodies], "angVel": [list(s.angVel) for s in bodies],
            "force": [list(O.forces.f(b.id)) for b in O.bodies], "contacts": law.contactArrays(),
            "plastic": law.totalPlasticDissipation(), "contacts_seen": len(contacts_seen),
            "visited": len(O.interactions), "real": O.interactions.countReal()}


#: a sphere (radius 0.01 m) against a box (half-extents 0.05, 0.05, 0.02 m) turned by an angle about
#: z: centre outside near a face, an edge and a corner, and inside (a granule pushed through a wall)
BOX_CASES = {"face": ((0.0, 0.059, 0.0), 0.0), "edge": ((0.057, 0.057, 0.0), 0.0),
             "corner": ((0.055, 0.055, 0.025), 0.0), "inside": ((0.01, 0.045, 0.0), 0.0),
             "turned face": ((0.0, 0.059, 0.0), 0.3), "turned inside": ((0.03, 0.02, 0.015), 0.7)}


def geometries(step):
    """The ScGeom of each box-sphere case and of two overlapping spheres, after one step."""
    from yade import Quaternion, Vector3, utils
    out = {}
    for name, (centre, angle) in {**BOX_CASES, "spheres": (None, 0.0)}.items():
        O.reset()
        O.engines = [wrapper.ForceResetter(),
                     wrapper.InsertionSortCollider([wrapper.Bo1_Sphere_Aabb(), wrapper.Bo1_Box_Aabb()]),
                     wrapper.InteractionLoop(geometry_functors(shear=(step == "yade")),
                                             [wrapper.Ip2_BrakeMat_BrakeMat_BrakePhys()],
                                             [wrapper.Law2_ScGeom_BrakePhys_Brake()]),
                     wrapper.NewtonIntegrator(damping=0.0)]  # the collider wants one
        mat = wrapper.BrakeMat()
        O.materials.append(mat)
        if centre is None:
            O.bodies.append(utils.sphere((0, 0, 0), 0.02, material=mat))
            O.bodies.append(utils.sphere((0.0299, 0.001, 0.0005), 0.01, material=mat))
        else:
            box = utils.box((0, 0, 0), (0.05, 0.05, 0.02), material=mat, fixed=True)
            box.state.ori = Quaternion(Vector3(0, 0, 1), angle)
            O.bodies.append(box)
            O.bodies.append(utils.sphere(centre, 0.01, material=mat))
        O.dt = 1e-9
        O.step()
        g = O.interactions[0, 1].geom
        out[name] = {"normal": list(g.normal), "penetrationDepth": g.penetrationDepth,
                     "contactPoint": list(g.contactPoint), "radii": [g.refR1, g.refR2]}
    return out


def main(out):
    results = {case: {step: impact(case, step) for step in ("lean", "yade")} for case in CASES}
    results["geometries"] = {step: geometries(step) for step in ("lean", "yade")}
    with open(out, "w") as f:
        json.dump(results, f)


if __name__ == "__main__":
    main(sys.argv[1])
