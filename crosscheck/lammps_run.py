"""The same impact in LAMMPS (the project's build, GRANULAR package and Brake's law), from a jammed
YADE state.

Export: the state's network.npz (granule centres, radii, masses, wall faces; for a Brake state each
contact's d_max and E_p) becomes a LAMMPS data file and a history file for fix brake/contacts; the
walls are plane regions with fix wall/gran/region, the piston's region moving at u_p.
Facts checked by tests/test_crosscheck.py and tests/test_lammps_law.py with single contacts:
- LAMMPS gives a finite-size particle the mass rho 4/3 pi r^3 even in a 2D run, so the density of
  each atom is its YADE mass over 4/3 pi r^3;
- pair hertz/material and the walls use E* = E / (2 (1 - nu^2)), as the study, and a flat wall
  contact has R* = R, as in the plugin; the brake sub-model (contact_law/lammps/) computes the same.
Output: a run directory in the YADE format (params.json, summary.json, series.npz), so the analysis
reads both engines without special cases.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from contact_law import Material, Pair
from protocol import rules, study
from protocol.params import ImpactParams
from protocol.store import ROOT, atomic_write_json, recorded_material

#: the LAMMPS the project builds (setup/build_lammps.sh; make lammps links it here)
LMP = ROOT / "build" / "lammps" / "lmp"
#: frictionless and undamped, for both laws (damping mass_velocity with the normal model's damping
#: coefficient, 0: LAMMPS asks for a damping model)
NO_FRICTION = "damping mass_velocity tangential linear_nohistory 0.0 0.0"


class EngineMissing(RuntimeError):
    """An engine the command needs is not built; the message names the make target that builds it."""


def lammps_binary() -> Path:
    """The project's lmp, or EngineMissing naming the target that builds it."""
    if not os.access(LMP, os.X_OK):
        shown = LMP.relative_to(ROOT) if LMP.is_relative_to(ROOT) else LMP
        raise EngineMissing(f"LAMMPS with Brake's law is not built ({shown} is missing): run `make lammps` "
                            "(or `make setup`)")
    return LMP


def require_lammps(program: str) -> Path:
    """lammps_binary(), or the command `program` ends with its one-line message."""
    try:
        return lammps_binary()
    except EngineMissing as missing:
        raise SystemExit(f"{program}: {missing}")


def origin_of(yade_run_dir: Path) -> str:
    """What a LAMMPS twin of a YADE run is made from: that run's summary and this LAMMPS build
    (its stamp: version, options, the choice of styles and the law's sources), as one SHA-256."""
    stamp = lammps_binary().resolve().parent.parent / ".setup-complete"
    text = (yade_run_dir / "summary.json").read_bytes() + (stamp.read_bytes() if stamp.exists() else b"")
    return hashlib.sha256(text).hexdigest()


def law_coefficients(law: str, material: Material) -> str:
    """The granular model of a pair_coeff or a fix wall/gran, for `law` ("hertz" or "brake")."""
    if law == "hertz":
        return f"hertz/material {material.young!r} 0.0 {material.poisson!r} {NO_FRICTION}"
    if law == "brake":
        m = material
        return f"brake {m.young!r} {m.poisson!r} {m.sigma_y!r} {m.n!r} {m.p0!r} {NO_FRICTION}"
    raise ValueError(f"law must be 'hertz' or 'brake', got {law!r}")


def write_history(network: dict, path: Path) -> int:
    """fix brake/contacts' history file of a Brake state: "tag_i tag_j d_max E_p" per contact that
    has one (tags: granule id - FIRST_GRANULE + 1; wall id w becomes -(w + 1)). Returns the count."""
    id1, id2 = (np.asarray(network[k], int) for k in ("contact_id1", "contact_id2"))
    d_max, E_p = (np.asarray(network[k], float) for k in ("contact_d_max", "contact_E_p"))

    def tag(body):
        return np.where(body >= study.FIRST_GRANULE, body - study.FIRST_GRANULE + 1, -(body + 1))

    a, b = tag(id1), tag(id2)
    first, second = np.where(a > 0, a, b), np.where(a > 0, b, a)  # a wall always second
    keep = d_max > 0
    lines = [f"{i} {j} {dm!r} {e!r}" for i, j, dm, e in zip(first[keep], second[keep], d_max[keep], E_p[keep])]
    path.write_text("# tag_i tag_j d_max (m) E_p (J): the contacts of a YADE state\n" + "\n".join(lines) + "\n")
    return len(lines)


def write_data(network: dict, path: Path, margin: float = 0.1):
    """LAMMPS data file (atom_style sphere: id type diameter density x y z) of the granules."""
    x, y, r, m = network["x"], network["y"], network["radius"], network["mass"]
    x_l, x_r, y_b, y_t = (float(v) for v in network["faces"])
    density = m / (4.0 / 3.0 * math.pi * r**3)
    lines = ["LAMMPS data file: granules of a jammed YADE state", "", f"{len(x)} atoms", "1 atom types", "",
             f"{x_l - margin!r} {x_r + margin!r} xlo xhi", f"{y_b - margin!r} {y_t + margin!r} ylo yhi",
             f"{-2 * r.max()!r} {2 * r.max()!r} zlo zhi", "", "Atoms # sphere", ""]
    lines += [f"{i + 1} 1 {2 * r[i]!r} {density[i]!r} {x[i]!r} {y[i]!r} 0.0" for i in range(len(x))]
    path.write_text("\n".join(lines) + "\n")


def input_script(network, material: Material, u_p, dt, steps, record_every, skin, fixed_walls="region",
                 neigh_every=1, rotations=True, enforce_2d=True, piston_force=True, energy_file=True, frames=True,
                 precise=False, law="hertz", history=False):
    """The impact in LAMMPS. The defaults give the cross-check's input; the other options give the
    same physics faster (the benchmark's baseline, benchmarks/throughput.py):
    fixed_walls: "region" (every wall a wall/gran/region) or "plane" (the three fixed walls as
    wall/gran xplane/yplane planes, which LAMMPS evaluates faster; the piston, which moves, stays a
    region; the yplane pair gives an atom the force of the nearer wall only, the same physics while
    no granule touches both, as in a channel at least two big diameters wide).
    neigh_every: steps between the checks whether the neighbour list needs rebuilding (it is rebuilt
    when an atom has moved half the skin, so a check every few steps is exact while no atom moves
    that far between checks: LAMMPS counts "dangerous builds" otherwise). rotations: integrate
    the spin (nve/sphere) or not (nve; frictionless contacts exert no torque, so it stays zero).
    enforce_2d: fix enforce2d (z forces and velocities zeroed; here they are zero anyway: every
    centre lies in z = 0). law: "hertz" or "brake" (fix brake/contacts then sums E_p, U and the
    contacts; history: it hands the contacts the state's history from history.txt). Outputs:
    piston_force (the piston's per-contact forces, LAMMPS's `contacts` keyword, and their sum);
    energy_file: every step in forces.txt, step, [piston force,] KE[, E_p, U, contacts, yielded
    contacts, history lines taken] (Brake), with 17 digits if precise (LAMMPS's default prints 6);
    frames: the granules every record_every steps in dump.txt."""
    if fixed_walls not in ("region", "plane"):
        raise ValueError(f"fixed_walls must be 'region' or 'plane', got {fixed_walls!r}")
    x_l, x_r, y_b, y_t = (float(v) for v in network["faces"])
    model = law_coefficients(law, material)
    walls = {"piston": f"plane {x_l!r} 0 0 1 0 0 side in move v_px NULL NULL",
             "right": f"plane {x_r!r} 0 0 -1 0 0 side in", "bottom": f"plane 0 {y_b!r} 0 0 1 0 side in",
             "top": f"plane 0 {y_t!r} 0 0 -1 0 side in"}
    text = [
        "units si", "dimension 2", "boundary f f p", "atom_style sphere", "atom_modify map array",
        "comm_modify vel yes", "read_data data.lmp",
        "pair_style granular", f"pair_coeff * * {model}",
        f"neighbor {skin!r} bin", f"neigh_modify delay 0 every {int(neigh_every)} check yes", f"timestep {dt!r}",
        f"variable px equal {u_p!r}*time"]
    if law == "brake":
        text.append("fix brake all brake/contacts" + (" history history.txt" if history else ""))
    for name, spec in walls.items():
        if fixed_walls == "plane" and name != "piston":
            continue
        text.append(f"region {name} {spec}")
        text.append(f"fix w_{name} all wall/gran/region granular {model} region {name}"
                    + (" contacts" if name == "piston" and piston_force else ""))
    if fixed_walls == "plane":
        text += [f"fix w_right all wall/gran granular {model} xplane NULL {x_r!r}",
                 f"fix w_sides all wall/gran granular {model} yplane {y_b!r} {y_t!r}"]
    text.append("fix integrate all nve/sphere" if rotations else "fix integrate all nve")
    if enforce_2d:
        text.append("fix plane all enforce2d")
    if piston_force:
        text.append("compute fp all reduce sum f_w_piston[2]")
    text.append("compute ke all ke")
    if energy_file:
        columns = ("c_fp " if piston_force else "") + "c_ke" + (" f_brake[*]" if law == "brake" else "")
        text.append(f"fix out all ave/time 1 1 1 {columns} file forces.txt" + (' format " %.17g"' if precise else ""))
    if frames:
        text += [f"dump frames all custom {record_every} dump.txt id x y vx vy",
                 "dump_modify frames sort id format float %.17g"]
    text += ["thermo 10000", f"run {steps}"]
    return "\n".join(text) + "\n"


def read_dump(path: Path, n: int):
    """Frames of a LAMMPS text dump (dump custom): steps and arrays (frames, n) of x, y, vx, vy,
    rows in the order of the atom ids.

    Parsed by its ITEM: headers: TIMESTEP and NUMBER OF ATOMS (each followed by its value; the
    count must be n), BOX BOUNDS (three lines, whatever its flags: pp pp pp, xy xz yz ...), ATOMS
    (its column names; id, x, y, vx, vy are picked by name, in any order among other columns).
    Other sections (ITEM: UNITS, ITEM: TIME of dump_modify units/time yes) are skipped. A frame
    with fewer atom lines than announced (a run killed while writing) raises ValueError."""
    path = Path(path)
    lines = path.read_text().splitlines()

    def value(i):  # the line after the header at line i
        if i + 1 >= len(lines) or lines[i + 1].startswith("ITEM:"):
            raise ValueError(f"{path}: truncated dump: no value after {lines[i]!r} (line {i + 1})")
        return lines[i + 1].strip()

    wanted = ("id", "x", "y", "vx", "vy")
    steps, frames, ids0 = [], [], None
    step = count = None
    i, end = 0, len(lines)
    while i < end:
        line = lines[i]
        if not line.startswith("ITEM:"):
            if line.strip():
                raise ValueError(f"{path}: line {i + 1}: expected an ITEM: header, got {line[:80]!r}")
            i += 1
            continue
        item = line[len("ITEM:"):].strip()
        if item == "TIMESTEP":
            if step is not None:
                raise ValueError(f"{path}: step {step} has no ITEM: ATOMS section (line {i + 1})")
            step, count = int(value(i)), None
            i += 2
        elif item == "NUMBER OF ATOMS":
            count = int(value(i))
            if count != n:
                raise ValueError(f"{path}: step {step}: {count} atoms in the dump, expected {n}")
            i += 2
        elif item.startswith("BOX BOUNDS"):
            box = lines[i + 1:i + 4]
            if len(box) < 3 or any(b.startswith("ITEM:") for b in box):
                raise ValueError(f"{path}: truncated dump: step {step}: box bounds of fewer than 3 lines")
            i += 4
        elif item.split()[:1] == ["ATOMS"]:
            if step is None or count is None:
                raise ValueError(f"{path}: line {i + 1}: ITEM: ATOMS without a TIMESTEP and NUMBER OF ATOMS before it")
            names = item.split()[1:]
            missing = [c for c in wanted if c not in names]
            if missing:
                raise ValueError(f"{path}: step {step}: no column {', '.join(missing)} in {line!r}")
            block = lines[i + 1:i + 1 + count]
            if len(block) < count or any(b.startswith("ITEM:") for b in block):
                got = next((k for k, b in enumerate(block) if b.startswith("ITEM:")), len(block))
                raise ValueError(f"{path}: truncated dump: step {step} has {got} atom lines of {count}")
            try:
                data = np.loadtxt(block, usecols=[names.index(c) for c in wanted], ndmin=2)
            except ValueError as err:  # e.g. a last line cut short
                raise ValueError(f"{path}: truncated or malformed atom lines at step {step}: {err}") from None
            data = data[np.argsort(data[:, 0], kind="stable")]
            ids = data[:, 0]
            if ids0 is None:
                if np.any(ids[1:] == ids[:-1]):
                    raise ValueError(f"{path}: step {step}: repeated atom ids")
                ids0 = ids
            elif not np.array_equal(ids, ids0):
                raise ValueError(f"{path}: step {step}: atom ids differ from those of the first frame")
            steps.append(step)
            frames.append(data[:, 1:])
            step = count = None
            i += 1 + len(block)
        else:  # a section this reader does not use: skip its lines
            i += 1
            while i < end and not lines[i].startswith("ITEM:"):
                i += 1
    if step is not None:
        raise ValueError(f"{path}: truncated dump: step {step} has no atoms")
    if not frames:
        raise ValueError(f"{path}: no frame in the dump")
    data = np.stack(frames)  # (frames, n, 4): x, y, vx, vy
    return np.array(steps), data[:, :, 0], data[:, :, 1], data[:, :, 2], data[:, :, 3]


def contacts_of(x, y, radius, faces):
    """The contacts of one frame, from the positions alone (overlap d > 0, as both engines count a
    contact): their keys (granule pair i < j: i n + j; granule i on wall w: i n + n + w, the walls
    in the order of protocol.study, the piston first), overlaps d, effective radii R* and diameters
    (R1 + R2 between granules, 2R at a wall)."""
    n = len(x)
    i, j = cKDTree(np.column_stack([x, y])).query_pairs(2 * radius.max(), output_type="ndarray").T
    d = radius[i] + radius[j] - np.hypot(x[i] - x[j], y[i] - y[j])
    on = d > 0
    i, j, d = np.minimum(i, j)[on], np.maximum(i, j)[on], d[on]
    keys, overlaps = [i * n + j], [d]
    R_star, diameter = [1 / (1 / radius[i] + 1 / radius[j])], [radius[i] + radius[j]]
    x_l, x_r, y_b, y_t = faces
    for wall, gap in enumerate((x - x_l, x_r - x, y - y_b, y_t - y)):
        dw = radius - gap
        k = np.flatnonzero(dw > 0)
        keys.append(k * n + n + wall)
        overlaps.append(dw[k])
        R_star.append(radius[k])
        diameter.append(2 * radius[k])
    return tuple(np.concatenate(v) for v in (keys, overlaps, R_star, diameter))


def contact_records(series: dict, overlap_limit: float, material: Material) -> dict:
    """Per frame: n_contacts, n_new (pairs not in contact at the first frame), max_overlap_ratio
    (the largest overlap over overlap_limit times its diameter), and the Hertz law's elastic energy
    U = 2/5 F_H d; "yielded_at_impact": the share of the first frame's contacts past d_y (d > d_y,
    what the elastic law calls yielded)."""
    out = {"n_contacts": [], "n_new": [], "max_overlap_ratio": [], "U_hertz": []}
    first = None
    for k in range(len(series["t"])):
        faces = (series["x_piston"][k], series["x_right"], series["y_bottom"], series["y_top"])
        keys, d, R_star, diameter = contacts_of(series["x"][k], series["y"][k], series["radius"], faces)
        if first is None:
            first = keys
            d_y = np.array([Pair.of(material, R).d_y for R in R_star])
            out["yielded_at_impact"] = float(np.mean(d > d_y)) if len(d) else 0.0
        out["n_contacts"].append(len(keys))
        out["n_new"].append(int(np.count_nonzero(~np.isin(keys, first))))
        out["max_overlap_ratio"].append(float(np.max(d / (overlap_limit * diameter))) if len(d) else 0.0)
        out["U_hertz"].append(float(np.sum(0.4 * 4 / 3 * material.E_star * np.sqrt(R_star) * d**2.5)))
    return {k: np.asarray(v) for k, v in out.items()}


@dataclasses.dataclass(frozen=True)
class Impact:
    """What a LAMMPS impact needs: the law, the piston, the step and duration, the recording, the
    material, and the parameters its run directory records (those of the YADE run it twins, or of
    the state and impact parameters it was asked)."""

    law: str
    u_p: float
    dt: float
    steps: int
    record_interval: float
    overlap_limit: float
    material: Material
    params: dict  # params.json's content, in the YADE format
    P0: float
    P0_target: float
    stop_reason: str
    origin: str = ""

    @classmethod
    def twin_of(cls, yade_run_dir: Path, dt=None) -> "Impact":
        """The impact of a YADE run: same state, law, u_p, duration and recording; dt: another step
        for the same duration (the dt study)."""
        params = json.loads((yade_run_dir / "params.json").read_text())
        summary = json.loads((yade_run_dir / "summary.json").read_text())
        imp = params["impact"]
        dt = dt or imp["dt"]
        return cls(params["law"], imp["u_p"], dt, int(round(summary["t_end"] / dt)), imp["record_interval"],
                   float(imp["overlap_limit"]), recorded_material(params.get("request", {}).get("material")),
                   {**params, "impact": {**imp, "dt": dt}}, summary["P0"], summary["P0_target"],
                   f"the YADE run's duration ({summary['stop_reason']})", origin_of(yade_run_dir))

    @classmethod
    def from_state(cls, state_dir: Path, impact: "ImpactParams", t_end: float) -> "Impact":
        """An impact of the state in state_dir (its own law and material) for t_end seconds."""
        manifest = json.loads((state_dir / "manifest.json").read_text())
        jam = manifest["params"]
        params = {"impact": impact.as_dict(), "law": jam["law"], "state": jam, "state_dir": str(state_dir),
                  "request": {"material": manifest["material"]}, "versions": manifest.get("versions", {})}
        return cls(jam["law"], impact.u_p, impact.dt, int(round(t_end / impact.dt)), impact.record_interval,
                   impact.overlap_limit, recorded_material(manifest["material"]), params,
                   manifest["report"]["P0"], jam["P0"], f"the duration asked ({t_end:g} s)")

    @property
    def record_every(self) -> int:
        return max(1, int(round(self.record_interval / self.dt)))


def run_lammps(directory: Path, launcher=()) -> float:
    """lmp -in in.impact in directory, behind `launcher` (e.g. mpirun -np 2, srun -n 4); its wall
    time (s). A failure raises with the end of LAMMPS's log."""
    command = [*launcher, str(lammps_binary()), "-in", "in.impact", "-log", "lammps.log", "-screen", "none"]
    t0 = time.time()
    with open(directory / "log.txt", "w") as out:
        proc = subprocess.run(command, cwd=directory, stdout=out, stderr=subprocess.STDOUT)
    if proc.returncode != 0:
        log = directory / "lammps.log"
        tail = "\n".join((log.read_text() if log.exists() else (directory / "log.txt").read_text()).splitlines()[-8:])
        raise RuntimeError(f"LAMMPS failed (exit {proc.returncode}):\n{tail}")
    return time.time() - t0


def mpirun(ranks: int) -> list[str]:
    """The launcher of `ranks` MPI ranks on this machine (none for one). OpenMPI refuses root
    unless told (a container's or CI's root): then it is told."""
    root = ["--allow-run-as-root"] if os.geteuid() == 0 else []
    return [] if ranks <= 1 else ["mpirun", *root, "--oversubscribe", "-np", str(ranks)]


def run(state_dir: Path, impact: Impact, out_dir: Path, launcher=(), log=print) -> dict:
    """The impact in LAMMPS from the jammed state in state_dir, written to out_dir when complete
    (built beside it in a hidden directory, removed if LAMMPS fails)."""
    network = dict(np.load(state_dir / "network.npz"))
    work = out_dir.with_name(f".{out_dir.name}.partial")
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    try:
        history = prepare(work, network, impact)
        wall = run_lammps(work, launcher)
        series = collect(work, network, impact, history)
        summary = write_run(work, out_dir.name, series, impact, wall, launcher)
    except BaseException:
        shutil.rmtree(work, ignore_errors=True)
        raise
    shutil.rmtree(out_dir, ignore_errors=True)
    work.rename(out_dir)
    log(f"lammps: {impact.steps} steps in {wall:.1f} s ({impact.steps / wall:.0f} steps/s"
        f"{', ' + ' '.join(launcher) if launcher else ''})")
    return summary


def twin(yade_run_dir: Path, out_dir: Path, launcher=(), log=print) -> Path:
    """The LAMMPS twin of a YADE run in out_dir, from that run's state: kept when it is complete and
    was made from this YADE summary by this LAMMPS build, made again otherwise."""
    impact = Impact.twin_of(yade_run_dir)
    params = out_dir / "params.json"
    if (out_dir / "summary.json").exists() and json.loads(params.read_text()).get("origin") == impact.origin:
        return out_dir
    state_dir = Path(json.loads((yade_run_dir / "params.json").read_text())["state_dir"])
    run(state_dir, impact, out_dir, launcher=launcher, log=log)
    return out_dir


def prepare(work: Path, network: dict, impact: Impact) -> bool:
    """The data file, the state's contact histories (Brake) and the input; whether a history was given."""
    write_data(network, work / "data.lmp")
    history = impact.law == "brake" and write_history(network, work / "history.txt") > 0
    script = input_script(network, impact.material, impact.u_p, impact.dt, impact.steps, impact.record_every,
                          skin=0.2 * network["radius"].min(), law=impact.law, history=history, precise=True)
    (work / "in.impact").write_text(script)
    return history


def collect(work: Path, network: dict, impact: Impact, history: bool) -> dict:
    """The records of the run, as YADE's series.npz holds them."""
    forces = np.loadtxt(work / "forces.txt", ndmin=2)  # step, F on the granules from the piston, KE[, Brake sums]
    fsteps, x, y, vx, vy = read_dump(work / "dump.txt", len(network["x"]))
    pick = np.searchsorted(forces[:, 0].astype(int), fsteps)
    F_all, u_p, dt = forces[:, 1], impact.u_p, impact.dt
    # W summed every step as in YADE (the trapezoid of the forces at the ends of the step's travel)
    W_all = np.concatenate([[0.0], np.cumsum(0.5 * (F_all[:-1] + F_all[1:]) * u_p * dt)])
    x_l, x_r, y_b, y_t = (float(v) for v in network["faces"])
    series = {"t": fsteps * dt, "step": fsteps, "dt": np.full(len(fsteps), dt), "x_piston": x_l + u_p * fsteps * dt,
              "F_piston": F_all[pick], "W": W_all[pick], "KE": forces[pick, 2], "x": x, "y": y, "vx": vx, "vy": vy,
              "mass": network["mass"], "radius": network["radius"], "x_right": x_r, "y_bottom": y_b, "y_top": y_t,
              "u_p": u_p}
    counted = contact_records(series, impact.overlap_limit, impact.material)
    series.update({k: counted[k] for k in ("n_contacts", "n_new", "max_overlap_ratio")})
    if impact.law != "brake":
        return {**series, "E_p": np.zeros(len(fsteps)), "U": counted["U_hertz"],
                "yielded_at_impact": counted["yielded_at_impact"]}
    E_p, U, contacts, yielded, taken = forces[:, 3:8].T
    expected = len((work / "history.txt").read_text().splitlines()) - 1 if history else 0
    if taken[-1] != expected:
        raise RuntimeError(f"LAMMPS: {int(taken[-1])} contacts of the state took their history, expected "
                           f"{expected} (every line of history.txt)")
    return {**series, "E_p": E_p[pick], "U": U[pick], "law_contacts": contacts[pick],
            "yielded_at_impact": float(yielded[0] / contacts[0]) if contacts[0] else 0.0}


def write_run(work: Path, key: str, series: dict, impact: Impact, wall: float, launcher) -> dict:
    """series.npz, params.json, then summary.json (a run with a summary is complete)."""
    yielded = series.pop("yielded_at_impact")
    np.savez(work / "series.npz", **series)
    for raw in ("dump.txt", "forces.txt"):  # their content is in series.npz now
        (work / raw).unlink()
    version = (work / "lammps.log").read_text().splitlines()[0].strip()
    atomic_write_json(work / "params.json", {**impact.params, "engine": "lammps", "lammps": version,
                                             "launcher": list(launcher), "origin": impact.origin})
    balance = rules.balance_error(series["W"][-1], series["KE"][-1] - series["KE"][0],
                                  series["U"][-1] - series["U"][0], series["E_p"][-1] - series["E_p"][0])
    summary = {"key": key, "engine": "lammps", "status": "ok", "stop_reason": impact.stop_reason, "law": impact.law,
               "u_p": impact.u_p, "dt": impact.dt, "steps": impact.steps, "t_end": impact.steps * impact.dt,
               "wall_time_s": wall, "steps_per_s": impact.steps / wall, "launcher": " ".join(launcher),
               "P0": impact.P0, "P0_target": impact.P0_target, "W": float(series["W"][-1]),
               **rules.balance_record(balance), "E_p": float(series["E_p"][-1]), "n_new": int(series["n_new"][-1]),
               "yielded_fraction_at_impact": yielded}
    atomic_write_json(work / "summary.json", summary)
    return summary


def main(argv=None):
    """python3 -m crosscheck.lammps_run STATE_DIR OUT_DIR --u_p U --t_end T [--dt DT] [--launcher 'srun']:
    one impact of a jammed state in LAMMPS (a cluster job's command; make crosscheck twins YADE runs)."""
    import argparse
    import shlex
    p = argparse.ArgumentParser(prog="python3 -m crosscheck.lammps_run", description=main.__doc__)
    p.add_argument("state_dir", type=Path)
    p.add_argument("out_dir", type=Path)
    p.add_argument("--u_p", type=float, required=True)
    p.add_argument("--t_end", type=float, required=True, help="duration of the impact (s)")
    p.add_argument("--dt", type=float, default=ImpactParams.dt)
    p.add_argument("--record_interval", type=float, default=ImpactParams.record_interval)
    p.add_argument("--launcher", default="", help="the MPI launcher and its options, e.g. 'srun' or 'mpirun -np 2'")
    a = p.parse_args(argv)
    require_lammps("lammps_run")
    if not (a.state_dir / "manifest.json").exists():
        raise SystemExit(f"lammps_run: {a.state_dir}: not a jammed state (no manifest.json): jam it with "
                         "yade_scripts/run.py --jam_only")
    try:
        impact = Impact.from_state(a.state_dir, ImpactParams(u_p=a.u_p, dt=a.dt, record_interval=a.record_interval),
                                   a.t_end)
        run(a.state_dir, impact, a.out_dir, launcher=shlex.split(a.launcher))
    except (EngineMissing, ValueError, RuntimeError) as error:
        raise SystemExit(f"lammps_run: {error}")


if __name__ == "__main__":
    main()
