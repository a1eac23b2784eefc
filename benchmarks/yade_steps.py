"""Time YADE steps of an impact from a cached state, without recording. Runs inside YADE.

    bin/yade -n -jT -x benchmarks/yade_steps.py STATE_DIR LAW STEPS OUT.json [--probe PERIOD]
        [--standard-step] [--verlet FACTOR] [--prefetch DISTANCE] [--array-step]
LAW: brake (the plugin), elastic (its Hertz switch), mindlin (YADE's own Hertz-Mindlin, no friction).
--probe: add the impact run's ImpactProbe, checking the critical step every PERIOD steps (0: the
probe sums the piston work only). --standard-step: YADE's own geometry functors and integrator
(Ig2_*_ScGeom, NewtonIntegrator) instead of the scenes' lean ones, the step before the lean one.
--prefetch: the interaction loop's prefetch distance (0: none there nor in the integrator).
--verlet: the collider's Verlet distance as this fraction of the smallest radius (YADE's default 0.5).
--array-step: the whole step on arrays (yade_scripts/ArrayStep.hpp; its skin is --verlet's fraction,
0.5 by default), with the probe's work and stability watch (every --probe steps) inside it.
Writes steps/s of wall and of CPU time, the engines' seconds, and how many interactions the
interaction loop visits per step (real contacts and the collider's potential ones).
"""

import argparse
import json
import sys
import time

from yade import wrapper

from yade_scripts import scene
from yade_scripts.jam import load_state
from yade_scripts.laws import (PREFETCH_DISTANCE, brake_law, geometry_functors, prefetch_interactions,
                               use_array_step, use_yade_hertz_mindlin)

O = wrapper.Omega()


def use_standard_step():
    """YADE's own Ig2 functors and NewtonIntegrator, same settings, before the first step."""
    loop = next(e for e in O.engines if isinstance(e, wrapper.InteractionLoop))
    hertzian = [f.hertzian for f in loop.geomDispatcher.functors if hasattr(f, "hertzian")]
    loop.geomDispatcher.functors = geometry_functors(hertzian_walls=hertzian[0], shear=True)
    O.engines = [wrapper.NewtonIntegrator(damping=e.damping, gravity=e.gravity, label="newton")
                 if isinstance(e, wrapper.NewtonIntegrator) else e for e in O.engines]
    collider().newton = scene.newton()  # the collider keeps the integrator it found first


def collider():
    return next(e for e in O.engines if isinstance(e, wrapper.InsertionSortCollider))


def main(argv):
    p = argparse.ArgumentParser(prog="benchmarks/yade_steps.py")
    p.add_argument("state_dir")
    p.add_argument("law", choices=("brake", "elastic", "mindlin"))
    p.add_argument("steps", type=int)
    p.add_argument("out")
    p.add_argument("--probe", type=int, default=None)
    p.add_argument("--standard-step", action="store_true")
    p.add_argument("--verlet", type=float, default=None)
    p.add_argument("--array-step", action="store_true")
    p.add_argument("--prefetch", type=int, default=PREFETCH_DISTANCE,
                   help="interactions ahead that the loop's memory is fetched (0: no prefetch, in the "
                        "interaction loop nor in the integrator)")
    a = p.parse_args(argv)
    load_state(a.state_dir)
    if a.standard_step:
        use_standard_step()
    if a.law == "mindlin":
        use_yade_hertz_mindlin()
    else:
        brake_law().elastic = (a.law == "elastic")
    prefetch_interactions(distance=a.prefetch)
    if a.prefetch == 0:
        scene.newton().prefetchDistance = 0
    if a.verlet is not None:
        collider().verletDist = -a.verlet  # negative: a fraction of the smallest radius
    scene.newton().damping = 0.0
    if a.array_step:
        if a.law == "mindlin" or a.standard_step:
            raise SystemExit("benchmarks/yade_steps.py: --array-step runs the plugin's law (brake or elastic) only")
        O.bodies[scene.LEFT].state.vel = (10.0, 0, 0)
        O.dt = 1e-7
        step = use_array_step(scene.FIRST_GRANULE, stability_period=a.probe or 0)
        if a.verlet is not None:
            step.skin = a.verlet
    elif a.probe is not None:
        engines = list(O.engines)
        engines.insert(engines.index(scene.newton()), wrapper.ImpactProbe(ids=[scene.LEFT], stabilityPeriod=a.probe))
        O.engines = engines
    O.dt = 1e-7
    O.bodies[scene.LEFT].state.vel = (10.0, 0, 0)
    O.run(200, True)  # warm-up: contacts made, caches filled
    O.timingEnabled = True
    for e in O.engines:
        e.execTime, e.execCount = 0, 0
    # the wall clock read inside the loop, after the first and the last step: O.run(n, True) waits
    # in 40 ms slices, which would add up to 40 ms to a run of about a second
    import builtins
    marks = []
    builtins._steps_mark = lambda: marks.append(time.perf_counter())  # PyRunner commands run in __main__
    O.engines = O.engines + [wrapper.PyRunner(command="_steps_mark()", firstIterRun=O.iter, iterPeriod=a.steps - 1)]
    collider_runs = 0 if a.array_step else collider().numAction
    cpu0 = time.process_time()
    O.run(a.steps, True)
    cpu = time.process_time() - cpu0
    if len(marks) != 2:
        raise RuntimeError(f"expected two time marks, got {len(marks)}")
    wall = (marks[1] - marks[0]) * a.steps / (a.steps - 1)  # the marks are steps - 1 steps apart
    engines = {type(e).__name__: e.execTime * 1e-9 for e in O.engines if not isinstance(e, wrapper.PyRunner)}
    if a.array_step:
        lists = {"visited": step.candidates, "contacts": step.contactCounts(1.0)["n_contacts"],
                 "verlet_dist": -step.skin, "collider_runs": step.rebuilds}
    else:
        lists = {"visited": len(O.interactions), "contacts": O.interactions.countReal(),
                 "verlet_dist": collider().verletDist, "collider_runs": collider().numAction - collider_runs}
    with open(a.out, "w") as f:
        json.dump({"law": a.law, "steps": a.steps, "wall_s": wall, "cpu_s": cpu, "steps_per_s": a.steps / wall,
                   "steps_per_cpu_s": a.steps / cpu, "granules": len(O.bodies) - scene.FIRST_GRANULE,
                   **lists, "engine_s": engines}, f)


if __name__ == "__main__":
    main(sys.argv[1:])
