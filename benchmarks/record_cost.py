"""What one record of the impact recorder costs, against the steps it interrupts. Runs inside YADE.

    bin/yade -n -j1 -x benchmarks/record_cost.py STATE_DIR OUT.json

Times, on the jammed state a few hundred steps into a 10 m/s impact: a step; a record as the
recorder makes it (contact counts from the C++ probe, the law's per-contact arrays only for every
10th record's force-chain snapshot); and a record that reads the per-contact arrays every time and
counts in numpy (how the recorder worked before the probe counted).
"""

import json
import sys
import time

import numpy as np
from yade import wrapper

from yade_scripts import scene
from yade_scripts.impact import STABILITY_PERIOD, Recorder
from yade_scripts.jam import load_state
from yade_scripts.laws import brake_law

O = wrapper.Omega()


def per_call(f, n=200):
    t0 = time.perf_counter()
    for _ in range(n):
        f()
    return (time.perf_counter() - t0) / n


def main(state_dir, out):
    load_state(state_dir)
    scene.newton().damping = 0.0
    O.dt = 1e-7
    O.bodies[scene.LEFT].state.vel = (10.0, 0, 0)
    probe = wrapper.ImpactProbe(ids=[scene.LEFT], stabilityPeriod=STABILITY_PERIOD)
    engines = list(O.engines)
    engines.insert(engines.index(scene.newton()), probe)
    O.engines = engines
    O.run(300, True)
    recorder = Recorder(probe, 0.25)
    law, n_bodies = brake_law(), len(O.bodies)
    initial = recorder.at_impact
    initial_keys = np.asarray(initial["id1"], np.int64) * n_bodies + np.asarray(initial["id2"], np.int64)

    def numpy_record():  # the former recorder's contact work, on top of the granule arrays
        scene.granule_arrays()
        c = law.contactArrays()
        d = np.asarray(c["d"])
        keys = np.asarray(c["id1"], np.int64) * n_bodies + np.asarray(c["id2"], np.int64)
        return len(d), int(np.sum(~np.isin(keys, initial_keys))), int(np.sum(c["yielded"])), float(d.max())

    # O.step, not O.run(n, True): its wait polls every 40 ms, which would quantise the step's time
    result = {"step_s": per_call(O.step, 2000), "record_s": per_call(lambda: recorder.record(True)),
              "record_numpy_contacts_s": per_call(numpy_record), "contacts": len(O.interactions)}
    with open(out, "w") as f:
        json.dump(result, f)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
