"""Jam a channel to a confining pressure P0 and cache the state (docs/model.md sections 3.1-3.4).

Runs inside YADE. Steps: random fill; compression (top and left walls inward) to P0 by energy
minimisation of the elastic packing (yade_scripts/packing.py; a fill's path through jamming is
kept, through_store, for all its P0); in YADE, damped relaxation on the array step (handed back to
YADE's engines with its contacts' histories, on_arrays) under the elastic law until the kinetic energy is at most JamParams.ke_max (1e-13 J) and P0 measured from the wall forces; for the
elastoplastic law, the switch to Brake and a second relaxation, starting from the cached elastic
state of the same packing (built first if missing), so one jam serves both laws. The state is saved atomically with a
manifest of its parameters, its material (name, its file's sha256, values) and code version; a state whose manifest does not match, or whose file
does not match its checksum, is rebuilt, never used.
"""

import contextlib
import dataclasses
import fcntl
import gzip
import json
import math
import os
import time
import zipfile
from pathlib import Path

import numpy as np
from yade import wrapper

from contact_law import Material
from yade_scripts import packing as pk
from yade_scripts import scene
from yade_scripts.laws import brake_law, leave_array_step, run_checked, use_array_step
from protocol.params import JamParams
from protocol.store import state_is_done
from protocol.store import (STATE_SOURCES, THROUGH_SOURCES, atomic_path, atomic_write_json, file_sha256, material_record,
                            recorded_material, sources_hash, versions)

O = wrapper.Omega()


def relax(ke_max, damping, log, step=None, max_steps=2_000_000, check_every=200, min_steps=1000):
    """Damped steps until the granules' kinetic energy is at most ke_max. Returns (steps, KE,
    rattlers stopped). step: the ArrayStep the scene runs on (on_arrays), or None for YADE's
    engines. A rattler (a granule without contacts) flies free in its cage, and
    Cundall's damping, proportional to the force, never slows it: after the switch to
    Brake at 250 kPa the contact network was at rest (net forces ~1e-7 N, no contact on the virgin
    curve) within 13,000 steps while one rattler at 5.7e-4 m/s held KE at 1.5e-8 J for 110,000
    more, losing energy only in rare, nearly elastic collisions. Rattlers are stopped at every check."""
    if step is None:
        scene.newton().damping = damping
    else:
        step.damping = damping
    O.dt = 0.3 * scene.critical_time_step(step)
    steps, ke, stopped = 0, math.inf, 0
    while steps < max_steps:
        run_checked(check_every)
        steps += check_every
        stopped += stop_rattlers(step)
        ke = scene.kinetic_energy(step)
        if steps % (50 * check_every) == 0:
            log(f"relax: {steps} steps, KE {ke:.3g} J")
            O.dt = 0.3 * scene.critical_time_step(step)  # contacts stiffen or soften as it settles
        if ke <= ke_max and steps >= min_steps:
            return steps, ke, stopped
    raise RuntimeError(f"relaxation did not reach KE <= {ke_max} J in {max_steps} steps (KE {ke:.3g} J)")


def stop_rattlers(step=None) -> int:
    """Zero the velocity of every moving granule that no contact touches (its net force is zero:
    the step clears it and only contacts add to it); returns how many. step: as for relax."""
    if step is not None:
        return step.stopRattlers()
    g = scene.granule_arrays()
    free = ~np.any(g.force, axis=1) & np.any(g.vel, axis=1)
    for i in np.flatnonzero(free):
        O.bodies[scene.FIRST_GRANULE + int(i)].state.vel = (0, 0, 0)
    return int(free.sum())


@contextlib.contextmanager
def on_arrays(damping):
    """Inside the block the scene steps on ArrayStep, with Cundall's damping; after it, the scene is
    given back to YADE's engines with its contacts' histories (laws.leave_array_step), to be saved
    as they would have left it. The relaxation costs what an impact's step does (5.6x YADE's
    engines on the study's channel; docs/speed-accuracy.md)."""
    engines = list(O.engines)
    scene.newton().damping = damping
    step = use_array_step(scene.FIRST_GRANULE, damping=damping)
    yield step
    leave_array_step(step, engines)


def settle(params: JamParams, step, log) -> dict:
    """Relax the scene on the array step and measure it: its pressure from the wall forces and its
    contacts (what a state's report records of the elastic state and of the Brake one)."""
    steps, ke, stopped = relax(params.ke_max, params.damping, log, step)
    step.publish(bodies=False)  # this step's wall forces, for the stress
    P, sxx, syy = scene.wall_stress(params.channel.stress_depth)
    return {"relax_steps": steps, "KE": ke, "rattler_stops": stopped, "P0": P, "sigma_xx": sxx, "sigma_yy": syy,
            "stress_ratio": syy / sxx, **contact_report(step)}


def contact_report(source=None):
    """The contacts of the law (or of source, the array step): how many, the coordination, the
    fractions over the yield force and yielded."""
    c = (source or brake_law()).contactArrays()
    F, F_y = np.asarray(c["F"]), np.asarray(c["F_y"])
    granule_pair = np.minimum(c["id1"], c["id2"]) >= scene.FIRST_GRANULE
    n_granules = len(O.bodies) - scene.FIRST_GRANULE
    return {"contacts": int(len(F)), "granule_contacts": int(granule_pair.sum()),
            "coordination": float(2 * granule_pair.sum() / n_granules),
            "over_yield_fraction": float(np.mean(F > F_y)) if len(F) else 0.0,
            "yielded_fraction": float(np.mean(c["yielded"])) if len(F) else 0.0}


def save_network(path, **extra):
    """Granules and contact network of the current scene (for force-chain figures and bounds)."""
    pos, _, _, mass, radius = scene.granule_arrays()
    c = brake_law().contactArrays()
    arrays = {f"contact_{k}": np.asarray(v) for k, v in c.items()}
    arrays.update(x=pos[:, 0], y=pos[:, 1], mass=mass, radius=radius, faces=np.asarray(scene.wall_faces()))
    arrays.update(extra)
    with atomic_path(path) as tmp:
        np.savez_compressed(tmp, **arrays)


def build_state(params: JamParams, material: Material, log=print, elastic_dir: Path | None = None,
                through=None) -> dict:
    """Fill, jam and relax in the current Omega; returns the report. material: the state's, which
    the numpy jam and the scene's BrakeMat take. elastic_dir: the cached elastic state of the same
    packing and material, from which a Brake state starts (the switch only). through: the store of
    the fill's path through jamming (through_store)."""
    t0 = time.time()
    if elastic_dir is None:
        fill = pk.random_fill(params.channel)
        fill_xy = fill.xy.copy()  # the random fill, before jamming (figure 1)
        packed, numpy_report = pk.jam(fill, material, params.P0, log=log, method=params.method, through=through)
        t_min = time.time() - t0
        scene.build(packed, material, elastic=True)
        with on_arrays(params.damping) as step:
            elastic = settle(params, step, log)
        report = {"minimisation": numpy_report, "minimisation_time_s": t_min, "elastic": elastic}
        log(f"jam: elastic state P0 {elastic['P0']:.5g} Pa, sigma_yy/sigma_xx {elastic['stress_ratio']:.3f}, "
            f"KE {elastic['KE']:.3g} J")
    else:
        elastic = load_state(elastic_dir)
        network = np.load(elastic_dir / "network.npz")
        fill_xy = np.column_stack([network["fill_x"], network["fill_y"]])
        report = {k: elastic["report"][k] for k in ("minimisation", "minimisation_time_s", "elastic")}
        report["elastic_state"] = str(elastic_dir.name)
        log(f"jam: starting from the elastic state {elastic_dir.name}")
    if params.law == "brake":
        brake_law().elastic = False
        with on_arrays(params.damping) as step:
            report["brake"] = settle(params, step, log)
        log(f"jam: after the switch to Brake P0 {report['brake']['P0']:.5g} Pa, yielded fraction "
            f"{report['brake']['yielded_fraction']:.4f}")
    # the jam controls the elastic state's pressure; under the fixed walls the switch to Brake lets
    # yielded contacts relax (docs/model.md section 3.4: re-equilibrate), so a Brake state carries a little less
    # (0.1% at 102 kPa, 2.6% at 350 kPa): recorded, not corrected
    if abs(report["elastic"]["P0"] / params.P0 - 1) > params.P_tol:
        raise RuntimeError(f"jammed state carries {report['elastic']['P0']:.5g} Pa, not P0 = {params.P0:.5g} Pa "
                           f"within {params.P_tol:.0%}")
    final = report[params.law if params.law == "brake" else "elastic"]
    if params.law == "brake":
        report["brake"]["P0_drop_at_switch"] = 1 - report["brake"]["P0"] / report["elastic"]["P0"]
    report["fill_xy"] = fill_xy.tolist()
    numpy_report = report["minimisation"]
    report.update(P0=final["P0"], stress_ratio=final["stress_ratio"],
                  area_fraction=numpy_report["area_fraction"], n_granules=params.channel.n_granules,
                  wall_time_s=time.time() - t0, faces=scene.wall_faces())
    return report


def jammed_state(params: JamParams, states_dir="states", log=print) -> Path:
    """Directory of the cached state for params, built (or rebuilt) when missing or not matching."""
    directory = Path(states_dir) / params.key
    directory.mkdir(parents=True, exist_ok=True)
    # one builder at a time: parallel runs of the same state wait for it instead of racing
    with open(directory / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if state_is_done(directory, params):
            log(f"jam: reusing {directory}")
            return directory
        if (directory / "state.yade.gz").exists() or (directory / "manifest.json").exists():
            log(f"jam: {directory} is stale, incomplete or corrupt: rebuilding it")
        # a Brake state is the elastic state of the same packing after the switch: jam once for both
        elastic = (jammed_state(dataclasses.replace(params, law="hertz"), states_dir, log)
                   if params.law == "brake" else None)
        return build_and_save(params, directory, log, elastic)


def save_scene(path: Path):
    """The scene as O.save writes it (YADE's binary archive, gzipped), written from Python: O.save
    loops for ever when the disk fills, where a write here raises DiskFull and leaves nothing."""
    data = gzip.compress(O.sceneToString(), compresslevel=6)
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())


def build_and_save(params: JamParams, directory: Path, log, elastic_dir: Path | None = None) -> Path:
    """Build the state in Omega and save it; the manifest, written last, marks it complete."""
    (directory / "manifest.json").unlink(missing_ok=True)
    material = material_record(params.material)  # read once: the state is made of what it records
    through = through_store(params, material, directory.parent / THROUGH_DIR, log)
    report = build_state(params, recorded_material(material), log, elastic_dir, through)
    fill_xy = np.asarray(report.pop("fill_xy"))
    save_network(directory / "network.npz", fill_x=fill_xy[:, 0], fill_y=fill_xy[:, 1])
    save_scene(directory / "state.yade.gz")
    atomic_write_json(directory / "manifest.json", {
        "params": params.as_dict(), "material": material, "code": sources_hash(STATE_SOURCES),
        "sha256": file_sha256(directory / "state.yade.gz"), "report": report, "versions": versions()})
    return directory


#: Where, beside the states, the fills' paths through jamming are kept (a file each).
THROUGH_DIR = "through"


def through_store(params: JamParams, material: dict, directory: Path, log):
    """The store of params' fill's path through jamming (packing.jam_through) for packing.jam: every
    P0 of one fill shares it, and it is most of a jam's cost (docs/jamming.md), so a campaign goes
    through jamming once per fill. A stored path is used only when it records the same fill and
    through-pressure (its key), the material as its file is now and the code that makes it; it is
    made again otherwise. One builder at a time, as for the states."""
    key = dataclasses.replace(params, P0=pk.through_pressure(params.P0), law="hertz").key
    path = Path(directory) / f"{key}.npz"
    record = json.dumps({"key": key, "material": material, "code": sources_hash(THROUGH_SOURCES)}, sort_keys=True)

    def through(compute):
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path.with_name(path.name + ".lock"), "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)
            stored = read_through(path, record, log)
            if stored is not None:
                log(f"jam: the path through jamming from {path}")
                return stored
            jammed, residual, evals = compute()
            with atomic_path(path) as tmp:
                np.savez(tmp, xy=jammed.xy, radii=jammed.radii, residual=residual, evaluations=evals, record=record,
                         walls=np.array([jammed.x_left, jammed.x_right, jammed.y_top]))
            return jammed, residual, evals
    return through


def read_through(path: Path, record: str, log):
    """(Packing, residual force, evaluations) of a stored path through jamming, or None when there is
    none, it records another fill, material or code, or it cannot be read (it is made again)."""
    if not path.exists():
        return None
    try:
        with np.load(path) as f:
            if str(f["record"]) != record:
                log(f"jam: {path} records another fill, material or code: making it again")
                return None
            x_left, x_right, y_top = (float(v) for v in f["walls"])
            return pk.Packing(f["xy"], f["radii"], x_left, x_right, y_top), float(f["residual"]), int(f["evaluations"])
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as error:  # truncated or not an npz: a cache, made again
        log(f"jam: {path} cannot be read ({error}): making it again")
        return None


def load_state(directory: Path) -> dict:
    """Load a cached state into Omega; returns its manifest."""
    manifest = json.loads((Path(directory) / "manifest.json").read_text())
    O.load(str(Path(directory) / "state.yade.gz"))
    return manifest
