"""The channel as a YADE scene: four box walls (the left one the piston) and the granules, all of one material.

Runs inside YADE. Body ids: walls first (LEFT, RIGHT, BOTTOM, TOP), then the granules in the order
of the packing. Granules move in the x-y plane without rotating (frictionless contacts exert no
torque on spheres, so blocking rotations changes nothing but the cost).
"""

from typing import NamedTuple

import numpy as np
from yade import Vector3, utils, wrapper

from contact_law import Material
from yade_scripts.laws import brake_mat, contact_engines, integrator
from protocol.study import BOTTOM, FIRST_GRANULE, LEFT, RIGHT, TOP
from yade_scripts.packing import stress_from_wall_forces

WALLS = (LEFT, RIGHT, BOTTOM, TOP)

O = wrapper.Omega()


def build(packing, material: Material, elastic=True, damping=0.0):
    """A fresh scene holding `packing` (yade_scripts.packing.Packing), walls and granules of
    `material` (contact_law.Material), with the given law."""
    O.reset()
    mat = brake_mat(material)
    O.materials.append(mat)
    r_max = float(packing.radii.max())
    t = 2 * r_max  # wall thickness: only the face matters
    depth = 2 * r_max  # extent in z, beyond every granule
    x_l, x_r, y_t = packing.x_left, packing.x_right, packing.y_top
    # bottom and top reach far to the left: the piston moves right, and they must stay under it
    span_x0, span_x1 = x_l - 0.5 * (x_r - x_l) - t, x_r + t
    boxes = [
        (Vector3(x_l - t / 2, y_t / 2, 0), Vector3(t / 2, 0.5 * y_t - 1e-9, depth)),  # piston
        (Vector3(x_r + t / 2, y_t / 2, 0), Vector3(t / 2, 0.5 * y_t - 1e-9, depth)),
        (Vector3((span_x0 + span_x1) / 2, -t / 2, 0), Vector3((span_x1 - span_x0) / 2, t / 2, depth)),
        (Vector3((span_x0 + span_x1) / 2, y_t + t / 2, 0), Vector3((span_x1 - span_x0) / 2, t / 2, depth)),
    ]
    for center, extents in boxes:
        O.bodies.append(utils.box(center, extents, material=mat, fixed=True))
    for (x, y), r in zip(packing.xy, packing.radii):
        body = utils.sphere(Vector3(float(x), float(y), 0.0), float(r), material=mat)
        body.state.blockedDOFs = "zXYZ"
        O.bodies.append(body)
    O.engines = contact_engines(elastic=elastic) + [integrator(damping)]
    return mat


def newton():
    for engine in O.engines:
        if isinstance(engine, wrapper.NewtonIntegrator):
            return engine
    raise LookupError("the scene has no NewtonIntegrator")


_READER = wrapper.ImpactProbe()  # not an engine of the scene: only its granuleData is used


class Granules(NamedTuple):
    pos: np.ndarray  # (n, 2) m
    vel: np.ndarray  # (n, 2) m/s
    force: np.ndarray  # (n, 2) N, of the last step's contacts
    mass: np.ndarray  # (n,) kg
    radius: np.ndarray  # (n,) m


def granule_rows(reader=_READER) -> np.ndarray:
    """The granules' state as read-only rows (8, n): x, y, vx, vy, fx, fy, mass, radius, read in one
    C++ pass into one buffer (ImpactProbe.granuleData) rather than by a Python loop over bodies.
    reader: what holds them, the bodies (through an ImpactProbe) or the array step
    (ArrayStep.granuleData)."""
    return np.frombuffer(reader.granuleData(FIRST_GRANULE)).reshape(8, -1)


def granule_arrays(reader=_READER) -> Granules:
    """granule_rows as (n, 2) and (n,) arrays, each its own writable, contiguous copy."""
    rows = granule_rows(reader)
    return Granules(np.ascontiguousarray(rows[0:2].T), np.ascontiguousarray(rows[2:4].T),
                    np.ascontiguousarray(rows[4:6].T), rows[6].copy(), rows[7].copy())


#: each wall's body, the axis it faces along and the side of its centre the inner face is on
_FACES = ((LEFT, 0, +1), (RIGHT, 0, -1), (BOTTOM, 1, +1), (TOP, 1, -1))


def _face(wall, axis, side) -> float:
    body = O.bodies[wall]
    return body.state.pos[axis] + side * body.shape.extents[axis]


def piston_face() -> float:
    """x of the left wall's inner face (wall_faces()[0], without the other three)."""
    return _face(*_FACES[0])


def wall_faces():
    """Inner face positions: x of the left and right walls, y of the bottom and top walls."""
    return [_face(*face) for face in _FACES]


def wall_stress(depth):
    """(P0, sigma_xx, sigma_yy) from the wall forces of the last step (packing.stress_from_wall_forces)."""
    x_l, x_r, y_b, y_t = wall_faces()
    F = [abs(O.forces.f(w)[axis]) for w, axis in ((LEFT, 0), (RIGHT, 0), (BOTTOM, 1), (TOP, 1))]
    return stress_from_wall_forces(F, x_r - x_l, y_t - y_b, depth)


def kinetic_energy(reader=None):
    """The granules' kinetic energy (J); reader: as for granule_arrays."""
    g = granule_arrays(reader or _READER)
    return float(0.5 * np.sum(g.mass * np.sum(g.vel**2, axis=1)))


def critical_time_step(step=None):
    """The critical step of the contacts now, by the one rule the run's stability watch applies
    (ImpactProbe.checkStability): min_i 2 sqrt(m_i / K_i), K_i the largest diagonal term of granule
    i's contact stiffness; a step above it is unstable for certain. step: the ArrayStep the scene
    runs on (which holds the contacts), or None for the scene's interactions."""
    contacts = step.contactCounts(1.0)["n_contacts"] if step is not None else O.interactions.countReal()
    if contacts == 0:  # contacts are made by the first step
        O.dt, saved = 1e-9, O.dt
        O.step()
        O.dt = saved
    probe = step if step is not None else wrapper.ImpactProbe()
    probe.checkStability()
    return float(probe.criticalDt)
