"""Short impacts on a small random channel (tests/yade_drivers/lean_step.py's), with the memory
prefetch of the interaction loop and of the integrator at several distances and without either, from the same start: every body's and
contact's numbers, and the contacts a brute-force search finds on the last positions, to a JSON file.

    bin/yade -n -x tests/yade_drivers/prefetch.py OUT.json

tests/test_step_cost.py compares them.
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
from yade_scripts.laws import brake_law, prefetch_interactions, run_checked  # noqa: E402

O = wrapper.Omega()
#: prefetch distances (0: none); 1 and 3 make the stages' distances 0 (the current interaction)
DISTANCES = (0, 1, 3, 16, 64)


def callbacks():
    loop = next(e for e in O.engines if isinstance(e, wrapper.InteractionLoop))
    return [(type(c).__name__, c.distance) for c in loop.callbacks]


def brute_force_contacts(pos, radius):
    """Pairs of granules (ids) whose discs overlap, every pair tried."""
    d = np.hypot(*(pos[:, None, :] - pos[None, :, :]).transpose(2, 0, 1))
    i, j = np.nonzero(np.triu(d < radius[:, None] + radius[None, :], k=1))
    return sorted([int(a) + scene.FIRST_GRANULE, int(b) + scene.FIRST_GRANULE] for a, b in zip(i, j))


def impact(distance):
    scene.build(small_packing(), Material.brass260(), elastic=False)
    built = callbacks()
    prefetch_interactions(distance=distance)
    prefetch_interactions(distance=distance)  # twice: still one callback
    scene.newton().prefetchDistance = distance // 2  # the integrator's too (0: none)
    shake()
    run_checked(3000)
    g = scene.granule_arrays()
    law = brake_law()
    real = sorted([i.id1, i.id2] for i in O.interactions if i.isReal and min(i.id1, i.id2) >= scene.FIRST_GRANULE)
    return {"built": built, "newton_default": type(scene.newton())().prefetchDistance, "callbacks": callbacks(), "pos": g.pos.tolist(), "vel": g.vel.tolist(),
            "force": g.force.tolist(), "contacts": law.contactArrays(), "plastic": law.totalPlasticDissipation(),
            "granule_contacts": real, "brute_force": brute_force_contacts(g.pos, g.radius),
            "visited": len(O.interactions)}


def main(out):
    with open(out, "w") as f:
        json.dump({str(d): impact(d) for d in DISTANCES}, f)


if __name__ == "__main__":
    main(sys.argv[1])
