"""Short impacts on a small random channel (tests/yade_drivers/lean_step.py's), once with the scenes'
own step and once with ArrayStep (yade_scripts/ArrayStep.hpp), from the same start: positions,
velocities, forces, contacts, energies, the piston work and the stability watch, every few hundred
steps, to a JSON file.

    bin/yade -n -x tests/yade_drivers/array_step.py OUT.json

Cases: brake (contacts made, yielded, unloaded and broken); hertz (the elastic switch); handed_over
(Brake, the array step adopting a scene whose contacts already carry a history); damped (Brake with
Cundall's damping, as a jammed state relaxes). tests/test_array_step.py compares the two steps. Also:
a scene given back to YADE's engines (laws.leave_array_step) against the array step going on.
"""

import json
import sys

import numpy as np
from yade import wrapper

from protocol.store import ROOT

sys.path.insert(0, str(ROOT / "tests" / "yade_drivers"))  # YADE runs a script without its folder on the path
from lean_step import shake, small_packing  # noqa: E402

from contact_law import Material  # noqa: E402
from yade_scripts import scene  # noqa: E402
from yade_scripts.laws import brake_law, leave_array_step, run_checked, use_array_step  # noqa: E402

O = wrapper.Omega()
CASES = {"brake": dict(elastic=False, before=0), "hertz": dict(elastic=True, before=0),
         "handed_over": dict(elastic=False, before=1500), "damped": dict(elastic=False, before=0, damping=0.7)}
CHUNKS, STEPS = 6, 500  # records every STEPS steps
OVERLAP_FRACTION = 0.05


def snapshot(law, probe):
    g = scene.granule_arrays()
    c = law.contactArrays()
    order = np.lexsort((c["id2"], c["id1"]))
    return {"pos": g.pos.tolist(), "vel": g.vel.tolist(), "force": g.force.tolist(),
            "piston_force": O.forces.f(scene.LEFT)[0], "piston_x": O.bodies[scene.LEFT].state.pos[0],
            "contacts": {k: np.asarray(v)[order].tolist() for k, v in c.items()},
            "U": law.elasticEnergy(), "E_p_total": law.totalPlasticDissipation(), "E_p_now": law.plasticEnergy(),
            "W": probe.work, "counts": dict(probe.contactCounts(OVERLAP_FRACTION)),
            "critical_dt": probe.criticalDt, "kn_max": probe.knMax}


def impact(case, step):
    options = CASES[case]
    damping = options.get("damping", 0.0)
    scene.build(small_packing(), Material.brass260(), elastic=options["elastic"], damping=damping)
    shake()
    if options["before"]:
        run_checked(options["before"])  # the scene's own step makes and loads contacts first
    if step == "arrays":
        law = probe = use_array_step(scene.FIRST_GRANULE, stability_period=10, damping=damping)
        publish = law.publish
    else:
        law = brake_law()
        probe = wrapper.ImpactProbe(ids=[scene.LEFT], stabilityPeriod=10)
        O.engines = O.engines[:-1] + [probe, O.engines[-1]]  # after the forces, before the motion
        publish = lambda: None  # noqa: E731
    probe.markContacts()
    out = []
    for _ in range(CHUNKS):
        run_checked(STEPS)
        record = {}
        if step == "arrays":  # what a record reads: the walls published alone, the granules from the arrays
            law.publish(bodies=False)
            record = {"walls_alone_piston_force": O.forces.f(scene.LEFT)[0],
                      "granules_from_step": np.frombuffer(law.granuleData(scene.FIRST_GRANULE)).tolist()}
        publish()
        out.append({**snapshot(law, probe), **record})
        if record:
            out[-1]["granules_from_bodies"] = np.frombuffer(wrapper.ImpactProbe().granuleData(scene.FIRST_GRANULE)).tolist()
    extra = {"rebuilds": law.rebuilds, "candidates": law.candidates} if step == "arrays" else {}
    return {"snapshots": out, **extra}


def by_pair(contacts):
    """Contact arrays as lists, in the order of (id1, id2)."""
    order = np.lexsort((contacts["id2"], contacts["id1"]))
    return {k: np.asarray(v)[order].tolist() for k, v in contacts.items()}


def given_back(leave):
    """Brake: 1,500 steps of the scene's own step, 1,000 on the array step, then 500 more, on YADE's
    engines after leave_array_step (leave) or on the array step. With leave, also what the scene
    holds just after it is given back, beside what the array step held."""
    scene.build(small_packing(), Material.brass260(), elastic=False)
    shake()
    run_checked(1500)
    engines = list(O.engines)
    step = use_array_step(scene.FIRST_GRANULE)
    run_checked(1000)
    out = {}
    if leave:
        leave_array_step(step, engines)
        held = by_pair(step.contactArrays())  # the array step's contacts where the granules are
        granules = np.frombuffer(step.granuleData(scene.FIRST_GRANULE)).tolist()
        law = brake_law()
        out["at_hand_back"] = {"held": held, "scene": by_pair(law.contactArrays()),
                               "granules_held": granules, "iter": O.iter, "dt": O.dt,
                               "granules_scene": np.frombuffer(wrapper.ImpactProbe().granuleData(scene.FIRST_GRANULE)).tolist(),
                               "E_p_total": [step.totalPlasticDissipation(), law.totalPlasticDissipation()]}
    else:
        law = step
    run_checked(500)
    if not leave:
        step.publish()
    g = scene.granule_arrays()
    out.update(pos=g.pos.tolist(), vel=g.vel.tolist(), U=law.elasticEnergy(), E_p_total=law.totalPlasticDissipation(),
               E_p_now=law.plasticEnergy())
    return out


def refusals():
    """What use_array_step and ArrayStep.adopt say of scenes the array step does not do."""
    out = {}
    for name, spoil in (("other damping", lambda: setattr(scene.newton(), "damping", 0.3)),
                        ("no granule", None), ("other material", lambda: setattr(O.bodies[7], "material", wrapper.FrictMat())),
                        ("energy tracking", lambda: setattr(O, "trackEnergy", True))):
        scene.build(small_packing(), Material.brass260(), elastic=False)
        if spoil:
            spoil()
        try:
            use_array_step(len(O.bodies) if name == "no granule" else scene.FIRST_GRANULE)
            out[name] = None
        except ValueError as error:
            out[name] = str(error)
        O.trackEnergy = False
    return out


def main(out):
    results = {case: {step: impact(case, step) for step in ("yade", "arrays")} for case in CASES}
    results["refusals"] = refusals()
    results["given_back"] = {"left": given_back(True), "stayed": given_back(False)}
    with open(out, "w") as f:
        json.dump(results, f)


if __name__ == "__main__":
    main(sys.argv[1])
