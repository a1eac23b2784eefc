"""Throughput on the same jammed full channel (P0 = 102 kPa): YADE with the Brake law, its elastic
switch and YADE's own Hertz-Mindlin, with 1 and 2 threads, against LAMMPS Hertz on one core, all
measured in this run. Prints a table (steps/s, granule-steps/s, ratio to LAMMPS, where YADE's time
goes by engine), the cost of the impact probe's stability watch (every step against every 10th),
the cost of a record against a step (before and after the probe counted contacts), and, where
`perf` works, where the Brake step goes by function group. Writes results/benchmark/throughput.{csv,md}.

    python3 -m benchmarks.throughput [--steps 5000]
"""

import argparse
import json
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from crosscheck.lammps_run import LMP, input_script, write_data
from contact_law import Material
from yade_scripts.params import JamParams
from yade_scripts.provenance import ROOT, WORK, atomic_write_text

YADE = ROOT / "bin" / "yade"
STABILITY_PERIOD = 10  # that of the impact runs, yade_scripts/impact.py (which needs YADE to import)


def state(law: str) -> Path:
    jam = JamParams(P0=102e3, law=law)
    directory = WORK / "states" / jam.key
    subprocess.run([str(YADE), "-n", "-j1", "-x", "yade_scripts/run.py", "--jam_only", "--P0", "102e3", "--law", law,
                    "--states", str(WORK / "states")], cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
    return directory


def yade(state_dir, law, threads, steps, probe_period=None, prefix=()):
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out.json"
        extra = [] if probe_period is None else [str(probe_period)]
        subprocess.run([*prefix, str(YADE), "-n", f"-j{threads}", "-x", "benchmarks/yade_steps.py", str(state_dir),
                        law, str(steps), str(out), *extra], cwd=ROOT, check=True, stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL)
        return json.loads(out.read_text())


#: Function groups of a YADE step, by the symbols perf reports (first match wins).
GROUPS = (("geometry (Ig2, ScGeom)", ("Ig2_", "ScGeom::")), ("contact law (Law2)", ("Law2_",)),
          ("contact physics (Ip2)", ("Ip2_",)), ("impact probe", ("ImpactProbe",)),
          ("integrator (Newton)", ("NewtonIntegrator",)), ("collider", ("Collider", "Bo1_", "Aabb")),
          ("interaction loop, forces, dispatch", ("InteractionLoop", "Dispatcher", "ForceContainer", "Interaction",
                                                  "sp_counted", "Body::byId", "omp_")),
          ("python, loader, kernel (start-up)", ("_Py", "Py", "_dl_", "do_lookup", "[k]", "python")))


def profile(state_dir, steps):
    """Shares of the Brake step by function group, from perf's samples; None if perf fails here."""
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / "perf.data"
        try:
            yade(state_dir, "brake", 1, steps, STABILITY_PERIOD,
                 prefix=("perf", "record", "-F", "999", "-q", "-o", str(data), "--"))
            text = subprocess.run(["perf", "report", "-i", str(data), "--stdio", "--no-children", "--sort", "dso,sym"],
                                  capture_output=True, text=True, check=True).stdout
        except (OSError, subprocess.CalledProcessError):
            return None
    shares = dict.fromkeys([g for g, _ in GROUPS] + ["other"], 0.0)
    for line in text.splitlines():
        parts = line.split()
        if not parts or not parts[0].endswith("%") or line.lstrip().startswith("#"):
            continue
        share, symbol = float(parts[0][:-1]) / 100, " ".join(parts[1:])
        group = next((g for g, keys in GROUPS if any(k in symbol for k in keys)), "other")
        shares[group] += share
    return shares


def record_cost(state_dir):
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out.json"
        subprocess.run([str(YADE), "-n", "-j1", "-x", "benchmarks/record_cost.py", str(state_dir), str(out)],
                       cwd=ROOT, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        return json.loads(out.read_text())


def lammps(state_dir, steps, fixed_walls, keep_energies=False):
    """Wall time of `steps` LAMMPS steps of the benchmark's impact; with keep_energies, also the
    kinetic energy of every step (the cross-check input's output, forces.txt)."""
    network = dict(np.load(state_dir / "network.npz"))
    with tempfile.TemporaryDirectory() as tmp:
        write_data(network, Path(tmp) / "data.lmp")
        script = input_script(network, Material.brass260(), 10.0, 1e-7, steps, record_every=10 * steps,
                              skin=0.2 * network["radius"].min(), fixed_walls=fixed_walls)
        if not keep_energies:
            script = script.replace("fix out all ave/time 1 1 1 c_fp c_ke file forces.txt\n", "")
        (Path(tmp) / "in.bench").write_text(script)
        t0 = time.perf_counter()
        subprocess.run([LMP, "-in", "in.bench", "-log", "none", "-screen", "none"], cwd=tmp, check=True)
        wall = time.perf_counter() - t0
        return (wall, np.loadtxt(Path(tmp) / "forces.txt")[:, 2]) if keep_energies else wall


def lammps_rate(state_dir, steps, fixed_walls):
    """LAMMPS steps/s without its start-up: the difference of two run lengths."""
    t_short, t_long = lammps(state_dir, 100, fixed_walls), lammps(state_dir, 100 + steps, fixed_walls)
    return steps / (t_long - t_short)


#: LAMMPS inputs of the same physics: the cross-check's (every wall a region) and the fixed walls as planes.
LAMMPS_INPUTS = {"region": "walls as regions (cross-check input)", "plane": "fixed walls as planes"}


def lammps_energies_agree(state_dir, steps):
    """Largest relative difference of the kinetic energy, step by step, between the two LAMMPS
    inputs: they must integrate the same physics for one to stand in for the other."""
    (_, ke_region), (_, ke_plane) = (lammps(state_dir, steps, w, keep_energies=True) for w in LAMMPS_INPUTS)
    late = ke_region > 1e-3 * ke_region.max()
    return float(np.max(np.abs(ke_plane[late] / ke_region[late] - 1)))


def measurements(hertz_state, brake_state, steps):
    """(row without the rate, function returning (steps/s, engine seconds)) for every configuration."""
    out = [({"engine": "LAMMPS", "law": f"hertz, {name}", "threads": 1},
            lambda walls=walls: (lammps_rate(hertz_state, steps, walls), {})) for walls, name in LAMMPS_INPUTS.items()]

    def of_yade(st, law, threads, period=None):
        def measure():
            r = yade(st, law, threads, steps, period)
            return r["steps_per_s"], r["engine_s"]
        return measure
    for threads in (1, 2):
        for law, st in (("brake", brake_state), ("elastic", hertz_state), ("mindlin", hertz_state)):
            out.append(({"engine": "YADE", "law": law, "threads": threads}, of_yade(st, law, threads)))
    # the stability watch of the impact probe: every step against every STABILITY_PERIOD steps
    for period in (None, 1, STABILITY_PERIOD):
        law = "brake" + ("" if period is None else f" + probe, watch every {period}")
        out.append(({"engine": "YADE", "law": law, "threads": 1}, of_yade(brake_state, "brake", 1, period)))
    return out


def main(argv=None):
    p = argparse.ArgumentParser(prog="python3 -m benchmarks.throughput", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--steps", type=int, default=5000)
    p.add_argument("--repeats", type=int, default=3,
                   help="rounds over all configurations, interleaved; each keeps its fastest (this machine is noisy)")
    a = p.parse_args(argv)
    hertz_state, brake_state = state("hertz"), state("brake")
    configs = measurements(hertz_state, brake_state, a.steps)
    results = [[] for _ in configs]  # per configuration, (steps/s, engine seconds) of every round
    for round_ in range(a.repeats):
        print(f"throughput: round {round_ + 1} of {a.repeats}", flush=True)
        for (_, measure), mine in zip(configs, results):
            mine.append(measure())
    rows = []
    for (row, _), mine in zip(configs, results):
        fastest, engine_s = max(mine, key=lambda m: m[0])
        slowest = min(rate for rate, _ in mine)
        total = sum(engine_s.values())
        rows.append({**row, "steps_per_s": fastest, "spread": (fastest - slowest) / fastest,
                     **{f"share_{k}": v / total for k, v in engine_s.items()}})
    # the baseline is LAMMPS at its fastest input of the same physics (checked below)
    lmp_rate = max(r["steps_per_s"] for r in rows if r["engine"] == "LAMMPS")
    ke_difference = lammps_energies_agree(hertz_state, a.steps)
    granules = 1375
    table = pd.DataFrame(rows)
    table["granule_steps_per_s"] = table.steps_per_s * granules
    table["ratio_to_lammps"] = table.steps_per_s / lmp_rate
    out = WORK / "results" / "benchmark"
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "throughput.csv", table.to_csv(index=False))
    shares = [c for c in table.columns if c.startswith("share_")]
    lines = [f"Throughput, full channel (1375 granules), P0 = 102 kPa, u_p = 10 m/s, dt = 1e-7 s, {a.steps} steps",
             f"(each the fastest of {a.repeats} interleaved rounds; spread: (fastest - slowest) / fastest)",
             f"(/ LAMMPS: against the fastest LAMMPS input, {lmp_rate:.0f} steps/s; its kinetic energy, step by step "
             f"over {a.steps} steps, differs from the cross-check input's by at most {ke_difference:.1e} of itself)",
             "", "| engine | law | threads | steps/s | spread | granule-steps/s | / LAMMPS | " +
             " | ".join(s[6:] for s in shares) + " |", "|" + "---|" * (7 + len(shares))]
    for _, r in table.iterrows():
        lines.append(f"| {r.engine} | {r.law} | {r.threads} | {r.steps_per_s:.0f} | {r.spread:.0%} | "
                     f"{r.granule_steps_per_s:.3g} | "
                     f"{r.ratio_to_lammps:.2f} | " + " | ".join("" if pd.isna(r[s]) else f"{r[s]:.0%}" for s in shares) + " |")
    rec = record_cost(brake_state)
    lines += ["", f"One record ({rec['contacts']} contacts): {rec['record_s'] * 1e3:.2f} ms = "
              f"{rec['record_s'] / rec['step_s']:.1f} steps; reading every contact's arrays and counting in numpy "
              f"instead: {rec['record_numpy_contacts_s'] * 1e3:.2f} ms = {rec['record_numpy_contacts_s'] / rec['step_s']:.1f} "
              f"steps (a step: {rec['step_s'] * 1e3:.3f} ms, with the probe)."]
    shares = profile(brake_state, a.steps)
    if shares:
        lines += ["", "Where a Brake step goes (perf samples, 1 thread, start-up included):", "",
                  "| function group | share |", "|---|---|"]
        lines += [f"| {g} | {v:.0%} |" for g, v in shares.items()]
    text = "\n".join(lines) + "\n"
    atomic_write_text(out / "throughput.md", text)
    print(text)


if __name__ == "__main__":
    main()
