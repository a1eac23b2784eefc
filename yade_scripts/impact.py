"""Drive the piston into a jammed state and record the shock (docs/model.md sections 3.5-3.7).

Runs inside YADE. The left wall moves right at u_p, no damping, fixed time step (NVE). Every
record_interval the recorder stores per granule x, y, v_x, v_y and the scene's scalars, all at one
instant (Recorder.record); the piston work W is summed every step by the ImpactProbe engine
(yade_scripts/ImpactProbe.cpp), or inside the array step (yade_scripts/ArrayStep.hpp, the default
step, which answers the law's and the probe's questions with the same names). The run stops by itself when the front (v_x above the lowest
threshold, protocol/rules.py) reaches the far zone next to the right wall, or at t_max, and stops
with a message naming the likely cause when it blows up (a non-finite state, an energy balance that
is off) or an overlap passes the law's range. Output: one directory with params.json, series.npz,
log.txt and summary.json.

Status of a run (rules.judge gives the order): "ok"; "beyond-law" (stopped when an overlap passed
the law's range: what it recorded is analysed, flagged); "unstable" (the step exceeded the critical
step of the contacts reached, found every few steps by the probe) and "blown-up" (non-finite state,
energy balance off, whatever else happened): no number of these is analysed.
"""

import dataclasses
import math
import time
from typing import NamedTuple
from pathlib import Path

import numpy as np
from yade import wrapper

from contact_law import Material, Pair
from protocol import rules
from yade_scripts import scene
from yade_scripts.jam import load_state
from yade_scripts.laws import brake_law, prefetch_interactions, run_checked, use_array_step
from protocol.params import ImpactParams
from protocol.store import atomic_path, atomic_write_json, recorded_material, versions

O = wrapper.Omega()


#: Steps between two checks of the critical step (benchmarks/throughput.py measures the cost).
STABILITY_PERIOD = 10
#: Steps after impact before the energy balance is judged.
BALANCE_AFTER_STEPS = 20


def on_arrays(probe) -> bool:
    """Whether the run steps on ArrayStep, which is its own probe and law, and holds the granules
    until it publishes them to the bodies."""
    return isinstance(probe, wrapper.ArrayStep)


class Frame(NamedTuple):
    """The granules at a record (m, m/s), in body-id order."""
    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray


class Recorder:
    """Frames of the granules and the scalars of the scene. The probe (C++) sums W every step and
    counts the contacts at each record; the law's per-contact arrays are read only for the
    force-chain snapshots (every 10th record), which keeps a record near a step's cost. With the
    array step, probe and law are the ArrayStep: the granules are read from its arrays, and the
    walls' forces published to the force container first."""

    def __init__(self, probe, max_overlap_fraction, law=None):
        self.probe = probe
        self.max_overlap_fraction = max_overlap_fraction
        self.t0, self.iter0 = O.time, O.iter  # the moment of impact
        self.law = law or brake_law()
        self.publish_walls = (lambda: probe.publish(bodies=False)) if on_arrays(probe) else (lambda: None)
        granules = scene.granule_arrays()
        self.mass, self.radius = granules.mass, granules.radius
        probe.markContacts()  # new contacts are those whose pair is not in contact now
        self.E_p0 = self.law.totalPlasticDissipation()
        self.KE0 = scene.kinetic_energy()
        self.U0 = self.law.elasticEnergy()
        self.at_impact = {k: np.asarray(v) for k, v in self.law.contactArrays().items()}
        self.columns = {k: [] for k in ("t", "step", "dt", "x_piston", "F_piston", "W", "KE", "U", "E_p",
                                        "n_contacts", "n_new", "max_overlap_ratio")}
        self.frames = {k: [] for k in ("x", "y", "vx", "vy")}
        # force chains and yielded contacts, every 10th record
        self.snapshots = {k: [] for k in ("frame", "id1", "id2", "F", "yielded")}
        self.seconds = 0.0

    def record(self, during_step=False):
        """One record, every quantity at the same instant t_n. during_step: called by a PyRunner
        after the integrator, where the forces, W, U and E_p are those of the positions x_n at
        which this step's contacts were computed (O.time is still t_n), while the integrator has
        already moved the granules to x_{n+1} with the half-step velocities v_{n+1/2}. The
        granules are taken back to t_n: x_n = x_{n+1} - dt v_{n+1/2}, v_n = v_{n+1/2} - dt/2 F_n/m
        (the velocity-Verlet velocity), and KE is that of v_n. Outside a step (before the first),
        the scene is at rest and is recorded as it is."""
        start = time.perf_counter()
        self.publish_walls()
        x, y, vx, vy, fx, fy = scene.granule_rows(self.probe)[:6]  # read-only views
        x_piston = scene.piston_face()
        if during_step:  # each component as the (n, 2) arrays would give it, element by element
            x, y = x - O.dt * vx, y - O.dt * vy
            kick = 0.5 * O.dt / self.mass
            vx, vy = vx - kick * fx, vy - kick * fy
            x_piston -= O.dt * O.bodies[scene.LEFT].state.vel[0]
        else:
            x, y, vx, vy = x.copy(), y.copy(), vx.copy(), vy.copy()
        ke = float(0.5 * np.sum(self.mass * (vx * vx + vy * vy)))
        row = {"t": O.time - self.t0, "step": O.iter - self.iter0, "dt": O.dt,
               "x_piston": x_piston, "F_piston": -O.forces.f(scene.LEFT)[0], "W": self.probe.work, "KE": ke,
               "U": self.law.elasticEnergy(), "E_p": self.law.totalPlasticDissipation() - self.E_p0,
               **self.probe.contactCounts(self.max_overlap_fraction)}
        for k, v in row.items():
            self.columns[k].append(v)
        frame = Frame(x, y, vx, vy)
        for k, v in frame._asdict().items():
            self.frames[k].append(v)
        frame_index = len(self.columns["t"]) - 1
        if frame_index % 10 == 0:
            c = self.law.contactArrays()
            self.snapshots["frame"].append(np.full(len(c["F"]), frame_index, dtype=np.int32))
            for k, kind in (("id1", np.int32), ("id2", np.int32), ("F", np.float32), ("yielded", bool)):
                self.snapshots[k].append(np.asarray(c[k], dtype=kind))
        self.seconds += time.perf_counter() - start
        return row, frame

    def balance_error(self, row):
        return rules.balance_error(row["W"], row["KE"] - self.KE0, row["U"] - self.U0, row["E_p"])

    def save(self, path, extra):
        arrays = {k: np.asarray(v) for k, v in self.columns.items()}
        arrays.update({k: np.asarray(v) for k, v in self.frames.items()})
        arrays.update(mass=self.mass, radius=self.radius)
        arrays.update({f"impact_{k}": v for k, v in self.at_impact.items()})
        arrays.update({f"snapshot_{k}": np.concatenate(v) if v else np.zeros(0)
                       for k, v in self.snapshots.items()})
        arrays.update({k: np.asarray(v) for k, v in extra.items()})
        # stored, not deflated: the frames are float64 positions and velocities that zlib shrinks
        # by a quarter only (15.9 -> 12.1 MB at 0.8 m/s), in 0.40 s against 0.013 s for this
        with atomic_path(path) as tmp:
            np.savez(tmp, **arrays)


def collision_time(u_p, material: Material):
    """Hertz contact duration of the two smallest granules (of `material`) meeting at u_p,
    t_c = 2.87 (m*^2 / (R* E*^2 u_p))^(1/5): the shortest event of the shock a step must resolve."""
    _, _, _, mass, radius = scene.granule_arrays()
    i = int(np.argmin(radius))
    pair = Pair.of(material, radius[i], radius[i])
    m_star = mass[i] / 2
    return 2.87 * (m_star**2 / (pair.R_star * pair.E_star**2 * u_p)) ** 0.2


def blow_up_cause(params, reason, material: Material, probe):
    probe.checkStability()  # the contacts now, whichever step holds them
    dt_crit = probe.criticalDt
    t_c = collision_time(params.u_p, material)
    if O.dt >= dt_crit:
        return (f"{reason}: the time step dt = {O.dt:g} s is above the critical step "
                f"{dt_crit:.3g} s of the contacts now; lower dt")
    if O.dt > t_c / 20:
        return (f"{reason}: the time step dt = {O.dt:g} s cannot resolve a collision at "
                f"u_p = {params.u_p:g} m/s (Hertz contact time {t_c:.3g} s, wants dt < {t_c / 20:.2g} s); "
                f"lower dt")
    return (f"{reason}: dt = {O.dt:g} s resolves collisions at u_p (contact time {t_c:.3g} s), so "
            f"the piston speed u_p = {params.u_p:g} m/s is likely too strong for the model")


def check_state(state_dir, manifest, params: ImpactParams) -> float:
    """Refuse a state the impact cannot start from: granules still moving faster than the run's
    lowest front threshold allows, or a step above the jammed state's critical step. Returns the
    speed of the fastest granule (m/s)."""
    v_rest = float(np.sqrt(np.max(np.sum(scene.granule_arrays().vel ** 2, axis=1))))
    if v_rest > rules.rest_speed_limit(params.u_p):
        raise ValueError(
            f"the state {Path(state_dir).name} is not at rest for u_p = {params.u_p:g} m/s: a granule moves at "
            f"{v_rest:.3g} m/s, above {1 / rules.REST_MARGIN:g} of the run's lowest front threshold "
            f"({rules.lowest_threshold(params.u_p):.3g} m/s), so the state's own motion would read as the "
            f"front; relax the state further (JamParams.ke_max, {manifest['params']['ke_max']:g} J) or "
            f"use a stronger piston")
    dt_crit = scene.critical_time_step()
    if params.dt >= dt_crit:
        raise ValueError(f"unstable time step: dt = {params.dt:g} s is above the critical step "
                         f"{dt_crit:.3g} s of the jammed state (2 sqrt(m/K)); choose a smaller dt")
    return v_rest


def set_up_impact(params: ImpactParams):
    """The scene of the impact: no damping, the step, the piston moving at u_p, spins freed if
    asked, and the probe (with the adaptive stepper, if asked) after the forces of the step, before
    the motion; or, for params.step "arrays", the array step in place of all of them. Returns (the
    probe, steps per record)."""
    newton = scene.newton()
    newton.damping = 0.0
    O.dt = params.dt
    piston = O.bodies[scene.LEFT]
    piston.state.vel = (params.u_p, 0, 0)
    if params.free_rotations:
        for body in O.bodies:
            if body.id >= scene.FIRST_GRANULE:
                body.state.blockedDOFs = "zXY"  # in-plane motion and spin about z
    steps_per_record = max(1, int(round(params.record_interval / params.dt)))
    # the watch runs at least once between two records, where the stop rules look at it
    stability_period = min(STABILITY_PERIOD, steps_per_record)
    if params.step == "arrays":
        return use_array_step(scene.FIRST_GRANULE, stability_period), steps_per_record
    probe = wrapper.ImpactProbe(ids=[scene.LEFT], stabilityPeriod=stability_period)
    engines = list(O.engines)
    if params.dt_safety > 0:
        engines.insert(engines.index(newton), wrapper.GlobalStiffnessTimeStepper(
            timestepSafetyCoefficient=params.dt_safety, timeStepUpdateInterval=1, defaultDt=params.dt,
            previousDt=params.dt))
    engines.insert(engines.index(newton), probe)
    O.engines = engines
    prefetch_interactions()  # a state saved before the prefetch existed gets it here
    O.dynDt = params.dt_safety > 0
    return probe, steps_per_record


class StopRules:
    """At every record, whether the run stops after this step, and why (rules.judge gives the
    order of the rules): the status and the reason of the last judgement that stopped it."""

    def __init__(self, params: ImpactParams, recorder: Recorder, x_right: float, material: Material, log=print):
        self.params, self.recorder, self.probe, self.log = params, recorder, recorder.probe, log
        self.material = material  # the state's: the contact time a blow-up is judged against
        self.x_right = x_right  # the right wall's face (m), which the far zone is counted from
        self.v_front = rules.lowest_threshold(params.u_p)
        self.reason, self.status = None, "ok"

    def check(self):
        """Record, then stop the run (after this step) if it is done, past the law or failed."""
        row, frame = self.recorder.record(during_step=True)
        err = self.recorder.balance_error(row)
        finite = all(bool(np.all(np.isfinite(v))) for v in frame)
        status = self.judge(row, frame, err, finite)
        if status is None:
            if len(self.recorder.columns["t"]) % 20 == 0:
                self.log(f"impact: t {row['t']:.4g} s, step {row['step']}, W {row['W']:.4g} J, "
                         f"balance {rules.balance_text(err)}, max v_x {frame.vx.max():.3g} m/s")
            return
        self.reason, self.status = self.why(status, row, err, finite), status
        O.stopAtIter = O.iter + 1  # the loop stops when this step ends

    def judge(self, row, frame, err, finite):
        """rules.judge of one record: None to go on, else the run's status."""
        params = self.params
        # judged once the first impulse is spread over a few steps and W is not round-off of U
        balance_judged = row["step"] >= BALANCE_AFTER_STEPS and row["W"] > 1e-3 * abs(self.recorder.U0)
        return rules.judge(
            unstable=self.probe.maxDtRatio > 1, finite=finite,
            balance_off=balance_judged and not abs(err) <= params.energy_tol,
            overlap_ratio=row["max_overlap_ratio"],
            front_arrived=bool(np.any(frame.x[frame.vx > self.v_front] > self.x_right - params.far_zone)),
            time_up=row["t"] >= params.t_max - 0.5 * params.dt)

    def why(self, status, row, err, finite) -> str:
        """The stop reason of `status`, in words, with the likely cause of a failure."""
        params = self.params
        if status == "unstable":
            return (f"unstable time step: dt = {O.dt:g} s exceeds the critical step "
                    f"{self.probe.minCriticalDt:.3g} s of the contacts reached by t = {row['t']:.3g} s "
                    f"(2 sqrt(m/K) of the stiffest granule); lower dt or set dt_safety")
        if status == "blown-up":
            what = f"energy balance off by {err:.1%} of the piston work" if finite else "non-finite positions or velocities"
            return blow_up_cause(params, what, self.material, self.probe)
        if status == "beyond-law":
            return (f"an overlap exceeds {params.overlap_limit:g} of the contact's diameter at "
                    f"t = {row['t']:.3g} s: past it the law is not meaningful (docs/model.md section 2), so "
                    f"the run stops there and is flagged")
        if row["t"] >= params.t_max - 0.5 * params.dt:
            return f"time limit t_max = {params.t_max:g} s"
        return f"front ({self.v_front:g} m/s) reached {params.far_zone:g} m from the right wall"


def record_runner(params: ImpactParams, steps_per_record: int):
    """(the PyRunner that calls the stop rules, the most steps the run may take). It runs first in
    the step whose contacts see the positions after n steps (t = n dt: the recorder takes every
    quantity back to that instant), then every n steps."""
    if params.dt_safety > 0:  # the step changes: record by simulated time
        runner = wrapper.PyRunner(virtPeriod=params.record_interval, command="_impact_check()")
        runner.virtLast = O.time
        return runner, 10**9  # the stop rules end the run (t_max among them)
    runner = wrapper.PyRunner(iterPeriod=steps_per_record, command="_impact_check()",
                              firstIterRun=O.iter + steps_per_record)
    return runner, int(math.ceil(params.t_max / params.dt)) + steps_per_record


def run_impact(params: ImpactParams, stop: StopRules, steps_per_record: int):
    """The impact from the first record to the stop, as one O.run with the stop rules called by a
    PyRunner (O.run(n, wait=True) in a loop would wait in 40 ms slices, which cost a third of the
    run). Returns (the critical step at impact, the wall time's start)."""
    import builtins
    builtins._impact_check = stop.check  # PyRunner commands run in the global namespace
    runner, max_steps = record_runner(params, steps_per_record)
    O.engines = O.engines + [runner]
    t0 = time.time()
    stop.recorder.record()
    stop.probe.checkStability()
    critical_dt_at_impact = stop.probe.criticalDt
    stop.probe.resetStability()
    try:
        run_checked(max_steps)
    finally:  # the recorder's frames go with the run, not with the next run of the process
        del builtins._impact_check
        if on_arrays(stop.probe):
            stop.probe.publish()  # the bodies as the array step left them
    return critical_dt_at_impact, t0


def summary_of(key, manifest, params: ImpactParams, stop: StopRules, wall, v_rest, critical_dt_at_impact) -> dict:
    """What summary.json reports of the run."""
    recorder, probe = stop.recorder, stop.probe
    last = {k: v[-1] for k, v in recorder.columns.items()}
    return {"key": key, "status": stop.status, "stop_reason": stop.reason, "law": manifest["params"]["law"],
            "P0_target": manifest["params"]["P0"], "P0": manifest["report"]["P0"],
            "u_p": params.u_p, "dt": params.dt, "steps": int(last["step"]), "t_end": last["t"],
            "wall_time_s": wall, "steps_per_s": last["step"] / wall if wall > 0 else None,
            "recorder_share": recorder.seconds / wall if wall > 0 else None,
            "W": last["W"], **rules.balance_record(recorder.balance_error(last)),
            "E_p": last["E_p"], "n_new": last["n_new"], "max_overlap_ratio": last["max_overlap_ratio"],
            "v_rest_max": v_rest,  # the fastest granule of the state, before the piston moved
            "dt_safety": params.dt_safety, "dt_mean": last["t"] / last["step"] if last["step"] else None,
            # the stability record: the critical step of the contacts (at impact, smallest over the
            # run), the stiffest contact and 2 sqrt(m_min / k_max) from it, the largest dt / dt_c
            "critical_dt_at_impact": critical_dt_at_impact, "critical_dt_min": probe.minCriticalDt,
            "kn_max": probe.knMax, "dt_ratio_max": probe.maxDtRatio,
            "critical_dt_pair": 2 * math.sqrt(float(recorder.mass.min()) / probe.knMax) if probe.knMax > 0 else None,
            "yielded_fraction_at_impact": float(np.mean(recorder.at_impact["yielded"]))
            if len(recorder.at_impact["yielded"]) else 0.0}


def save_run(out_dir: Path, stop: StopRules, summary: dict, params_json: dict):
    """series.npz, params.json, then summary.json: a run with a summary is complete."""
    params = stop.params
    saving = time.perf_counter()
    stop.recorder.save(out_dir / "series.npz", {"x_right": stop.x_right, "u_p": params.u_p, "dt_initial": params.dt})
    summary["save_s"] = time.perf_counter() - saving
    atomic_write_json(out_dir / "params.json", params_json)
    atomic_write_json(out_dir / "summary.json", summary)


def run(state_dir, params: ImpactParams, out_dir, request: dict, log=print):
    """One impact from a cached state. Returns the summary dict (also written to summary.json,
    its "status" one of rules.EXIT_CODES). request: what params.json records as the run's request
    (protocol.params.run_request), by which campaigns judge a run done."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "summary.json").unlink(missing_ok=True)
    manifest = load_state(state_dir)
    law = manifest["params"]["law"]
    brake_law().elastic = (law == "hertz")
    v_rest = check_state(state_dir, manifest, params)
    probe, steps_per_record = set_up_impact(params)
    recorder = Recorder(probe, params.overlap_limit, law=probe if on_arrays(probe) else None)
    stop = StopRules(params, recorder, scene.wall_faces()[1], recorded_material(manifest.get("material")), log)
    critical_dt_at_impact, t0 = run_impact(params, stop, steps_per_record)
    if stop.reason is None:  # the run ended without a judgement: it took every step it was given
        stop.reason = f"time limit t_max = {params.t_max:g} s"
    if stop.status != "ok":
        log(f"impact: STOPPED ({stop.status}), {stop.reason}")
    summary = summary_of(out_dir.name, manifest, params, stop, time.time() - t0, v_rest, critical_dt_at_impact)
    save_run(out_dir, stop, summary, {"impact": dataclasses.asdict(params), "law": law, "state": manifest["params"],
                                      "state_dir": str(state_dir), "request": request, "versions": versions()})
    return summary
