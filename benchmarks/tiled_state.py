"""A large jammed channel for the step-cost benchmark, made in seconds: copies of a jammed state tiled
along and across the channel. Runs inside YADE.

    bin/yade -n -j1 -x benchmarks/tiled_state.py SOURCE_STATE OUT_DIR NX NY

Copy (i, j) of the source's granules is mirrored in x when i is odd and in y when j is odd, so a
granule that touched a wall meets its own mirror image across the seam (an overlap twice its wall
overlap) and the tiled packing is as dense as the source everywhere. The walls are rebuilt around
the NX x NY copies (yade_scripts/scene.build: the campaign's scene and engine list), the packing is
relaxed briefly under damping, elastic then Brake, as the jam does (yade_scripts/jam.py), and its
velocities zeroed. Not a jammed state of the study (it is not at rest to the jam's 1e-13 J, its
contacts start virgin under Brake): a state of the right density and contact count whose step costs
what a jammed state's step costs. Writes OUT_DIR/state.yade.gz and a manifest that yade_scripts.jam.load_state reads.
"""

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from yade import wrapper

from protocol.store import atomic_write_json, recorded_material
from yade_scripts import scene
from yade_scripts.jam import load_state, save_scene
from yade_scripts.laws import brake_law, run_checked
from yade_scripts.packing import Packing

O = wrapper.Omega()

#: damped steps of each relaxation (elastic, then Brake), and the damping (that of JamParams)
RELAX_STEPS = 1000
DAMPING = 0.7


def mirrored(values, low, high, copy):
    """The coordinates of copy number `copy` of [low, high]: shifted by copy lengths, mirrored when odd."""
    span = high - low
    local = values - low if copy % 2 == 0 else high - values
    return low + copy * span + local


def tiled(packing: Packing, nx: int, ny: int) -> Packing:
    """nx copies along x and ny across, each mirrored about its seams."""
    xy, radii = [], []
    for i in range(nx):
        for j in range(ny):
            xy.append(np.column_stack([mirrored(packing.xy[:, 0], packing.x_left, packing.x_right, i),
                                       mirrored(packing.xy[:, 1], 0.0, packing.y_top, j)]))
            radii.append(packing.radii)
    return Packing(np.concatenate(xy), np.concatenate(radii), packing.x_left,
                   packing.x_left + nx * packing.length, ny * packing.y_top)


def relax(steps):
    scene.newton().damping = DAMPING
    O.dt = 0.3 * scene.critical_time_step()
    run_checked(steps)


def main(argv):
    p = argparse.ArgumentParser(prog="benchmarks/tiled_state.py")
    p.add_argument("source")
    p.add_argument("out")
    p.add_argument("nx", type=int)
    p.add_argument("ny", type=int)
    a = p.parse_args(argv)
    manifest = load_state(a.source)
    material = recorded_material(manifest["material"])
    g = scene.granule_arrays()
    x_l, x_r, y_b, y_t = scene.wall_faces()
    if abs(y_b) > 1e-12:
        raise ValueError(f"{a.source}: the bottom wall's face is at y = {y_b:g} m, not 0")
    source = Packing(g.pos, g.radius, x_l, x_r, y_t)
    packing = tiled(source, a.nx, a.ny)
    scene.build(packing, material, elastic=True)
    relax(RELAX_STEPS)
    brake_law().elastic = False
    relax(RELAX_STEPS)
    for b in O.bodies:
        b.state.vel = (0, 0, 0)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    save_scene(out / "state.yade.gz")
    params = json.loads(json.dumps(manifest["params"]))
    params["channel"].update(width=packing.y_top, length=packing.length, n_granules=len(packing.radii))
    atomic_write_json(out / "manifest.json", {"params": params, "material": manifest["material"],
                                              "report": {"tiled_from": str(a.source), "copies": [a.nx, a.ny]}})


if __name__ == "__main__":
    main(sys.argv[1:])
