"""Time YADE steps of an impact from a cached state, without recording. Runs inside YADE.

    bin/yade -n -jT -x benchmarks/yade_steps.py STATE_DIR LAW STEPS OUT.json [PROBE_PERIOD]
LAW: brake (the plugin), elastic (its Hertz switch), mindlin (YADE's own Hertz-Mindlin, no friction).
PROBE_PERIOD: add the impact run's ImpactProbe, checking the critical step every PROBE_PERIOD steps
(0: the probe sums the piston work only); omitted: no probe.
"""

import json
import sys
import time

from yade import wrapper

from yade_scripts import scene
from yade_scripts.jam import load_state
from yade_scripts.laws import brake_law, use_yade_hertz_mindlin

O = wrapper.Omega()


def main(state_dir, law, steps, out, probe_period=None):
    load_state(state_dir)
    if law == "mindlin":
        use_yade_hertz_mindlin()
    else:
        brake_law().elastic = (law == "elastic")
    scene.newton().damping = 0.0
    if probe_period is not None:
        engines = list(O.engines)
        engines.insert(engines.index(scene.newton()), wrapper.ImpactProbe(ids=[scene.LEFT], stabilityPeriod=probe_period))
        O.engines = engines
    O.dt = 1e-7
    O.bodies[scene.LEFT].state.vel = (10.0, 0, 0)
    O.run(200, True)  # warm-up: contacts made, caches filled
    O.timingEnabled = True
    for e in O.engines:
        e.execTime, e.execCount = 0, 0
    t0 = time.perf_counter()
    O.run(steps, True)
    wall = time.perf_counter() - t0
    engines = {type(e).__name__: e.execTime * 1e-9 for e in O.engines}
    with open(out, "w") as f:
        json.dump({"law": law, "steps": steps, "wall_s": wall, "steps_per_s": steps / wall,
                   "granules": len(O.bodies) - scene.FIRST_GRANULE, "contacts": len(O.interactions),
                   "engine_s": engines}, f)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4], int(sys.argv[5]) if len(sys.argv) > 5 else None)
