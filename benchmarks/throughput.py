"""Throughput on the same jammed full channel (P0 = 102 kPa): YADE with the Brake law, its elastic
switch and YADE's own Hertz-Mindlin, with 1 and 2 threads, against LAMMPS Hertz on one core, all
measured in this run. LAMMPS runs three inputs of the same physics: the cross-check's (every wall
a region), the fixed walls as planes, and the fastest found (the baseline; their kinetic energies
are compared step by step). YADE runs the scenes' lean step and, beside it, YADE's own geometry and
integrator (the step before the lean one), two other Verlet distances of the collider, and the impact
probe's stability watch; and the impacts' step on arrays (yade_scripts/ArrayStep.hpp). Prints a table (steps/s of wall and of CPU time, granule-steps/s, ratios
to the LAMMPS baseline, interactions visited per step against real contacts, where YADE's time
goes by engine), the cost of a record against a step, and, where `perf` works, where the Brake
step goes by function group, lean and standard. Writes results/benchmark/throughput.{csv,md}.

    python3 -m benchmarks.throughput [--steps 5000] [--repeats 3]
"""

import argparse
import json
import re
import resource
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from crosscheck.lammps_run import LMP, input_script, mpirun, write_data, write_history
from contact_law import Material
from protocol import study
from protocol.params import JamParams
from protocol.store import ROOT, WORK, atomic_write_text

YADE = ROOT / "bin" / "yade"
STABILITY_PERIOD = 10  # that of the impact runs, yade_scripts/impact.py (which needs YADE to import)

#: LAMMPS inputs of the same physics (crosscheck/lammps_run.input_script options). The last is the
#: fastest found and the baseline: planes for the fixed walls, the neighbour list checked every 10
#: steps (no dangerous build: checked), no spin integration and no enforce2d (frictionless contacts
#: in z = 0 give no torque and no z force), no per-contact output of the piston.
LAMMPS_INPUTS = {
    "region": ("walls as regions (cross-check input)", {}),
    "plane": ("fixed walls as planes", dict(fixed_walls="plane")),
    "fast": ("fastest: planes, neighbour check every 10 steps, nve, no enforce2d (baseline)",
             dict(fixed_walls="plane", neigh_every=10, rotations=False, enforce_2d=False, piston_force=False)),
}
BASELINE = "fast"
ARRAY_STEP_ROW = "brake, array step (the impacts' step)"


def state(law: str) -> Path:
    jam = JamParams(P0=102e3, law=law)
    directory = WORK / "states" / jam.key
    subprocess.run([str(YADE), "-n", "-j1", "-x", "yade_scripts/run.py", "--jam_only", "--P0", "102e3", "--law", law,
                    "--states", str(WORK / "states")], cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
    return directory


def yade(state_dir, law, threads, steps, options=(), prefix=()):
    """One run of benchmarks/yade_steps.py: its JSON (rates, engine seconds, interactions)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out.json"
        subprocess.run([*prefix, str(YADE), "-n", f"-j{threads}", "-x", "benchmarks/yade_steps.py", str(state_dir),
                        law, str(steps), str(out), *options], cwd=ROOT, check=True, stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL)
        return json.loads(out.read_text())


#: Function groups of a YADE step, by the symbols perf reports (first match wins).
GROUPS = (("geometry (Ig2, ScGeom)", ("Ig2_", "ScGeom::")), ("contact law (Law2)", ("Law2_", "BrakePhys::", "brake_law::")),
          ("contact physics (Ip2)", ("Ip2_",)), ("impact probe", ("ImpactProbe",)),
          ("integrator (Newton)", ("NewtonIntegrator",)), ("collider", ("Collider", "Bo1_", "Aabb")),
          ("interaction loop, forces, dispatch", ("InteractionLoop", "Dispatcher", "ForceContainer", "Interaction",
                                                  "sp_counted", "Body::byId", "BodyContainer", "omp_")),
          ("maths library (pow, cosh: the Brake law)", ("pow", "cosh", "exp", "__ieee754")),
          ("python, loader, kernel (start-up)", ("_Py", "Py", "_dl_", "do_lookup", "[k]", "python")))
STARTUP = GROUPS[-1][0]


def profile(state_dir, steps, options=()):
    """Shares of the Brake step by function group, from perf's samples; None if perf fails here."""
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / "perf.data"
        try:
            yade(state_dir, "brake", 1, steps, ("--probe", str(STABILITY_PERIOD), *options),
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


def lammps_script(network, steps, options, energies=False):
    """The benchmark's impact (u_p = 10 m/s, dt = 1e-7 s) as a LAMMPS input; energies: the kinetic
    energy of every step, to 17 digits, in forces.txt (else no output at all)."""
    return input_script(network, Material.brass260(), 10.0, study.DT, steps, record_every=steps,
                        skin=0.2 * network["radius"].min(), frames=False, energy_file=energies, precise=True,
                        **options)


def lammps(state_dir, steps, options, ranks=1):
    """(wall, CPU) seconds of `steps` LAMMPS steps of the benchmark's impact over `ranks` MPI ranks,
    start-up included; with Brake's law, the state's contact histories handed over."""
    network = dict(np.load(state_dir / "network.npz"))
    with tempfile.TemporaryDirectory() as tmp:
        write_data(network, Path(tmp) / "data.lmp")
        if options.get("history"):
            write_history(network, Path(tmp) / "history.txt")
        (Path(tmp) / "in.bench").write_text(lammps_script(network, steps, options))
        before, t0 = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
        subprocess.run([*mpirun(ranks), str(LMP), "-in", "in.bench", "-log", "none", "-screen", "none"], cwd=tmp,
                       check=True)
        wall, after = time.perf_counter() - t0, resource.getrusage(resource.RUSAGE_CHILDREN)
        return wall, (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)


def lammps_rates(state_dir, steps, options, ranks=1):
    """LAMMPS (steps/s of wall, of CPU time) without its start-up: the difference of two run lengths."""
    short, long_ = lammps(state_dir, 100, options, ranks), lammps(state_dir, 100 + steps, options, ranks)
    return steps / (long_[0] - short[0]), steps / (long_[1] - short[1])


def lammps_energies(state_dir, steps, options):
    """Kinetic energy of every step (17 digits) and the run's count of dangerous neighbour builds."""
    network = dict(np.load(state_dir / "network.npz"))
    with tempfile.TemporaryDirectory() as tmp:
        write_data(network, Path(tmp) / "data.lmp")
        (Path(tmp) / "in.check").write_text(lammps_script(network, steps, options, energies=True))
        subprocess.run([LMP, "-in", "in.check", "-log", "log.txt", "-screen", "none"], cwd=tmp, check=True)
        dangerous = re.search(r"Dangerous builds = (\d+)", (Path(tmp) / "log.txt").read_text())
        return np.loadtxt(Path(tmp) / "forces.txt")[:, -1], int(dangerous.group(1)) if dangerous else None


def lammps_energies_agree(state_dir, steps):
    """Per LAMMPS input: the largest relative difference of its kinetic energy from the cross-check
    input's, step by step (they must integrate the same physics for one to stand in for another),
    and its dangerous builds."""
    runs = {name: lammps_energies(state_dir, steps, options) for name, (_, options) in LAMMPS_INPUTS.items()}
    reference = runs["region"][0]
    late = reference > 1e-3 * reference.max()
    return {name: (float(np.max(np.abs(ke[late] / reference[late] - 1))), dangerous)
            for name, (ke, dangerous) in runs.items()}


def measurements(hertz_state, brake_state, steps):
    """(row without the rates, function returning the run's measurements) for every configuration."""
    out = []
    for name, (label, options) in LAMMPS_INPUTS.items():
        def of_lammps(options=options):
            wall, cpu = lammps_rates(hertz_state, steps, options)
            return {"steps_per_s": wall, "steps_per_cpu_s": cpu, "engine_s": {}}
        out.append(({"engine": "LAMMPS", "law": f"hertz, {label}", "threads": 1, "input": name}, of_lammps))
    # Brake's law in LAMMPS at the fastest input, on the Brake state with its contact histories, as
    # a user would run it instead of the project: 1 and 2 MPI ranks ("threads": the cores it uses)
    brake_options = {**LAMMPS_INPUTS[BASELINE][1], "law": "brake", "history": True}
    for ranks in (1, 2):
        def of_lammps_brake(ranks=ranks):
            wall, cpu = lammps_rates(brake_state, steps, brake_options, ranks)
            return {"steps_per_s": wall, "steps_per_cpu_s": cpu, "engine_s": {}}
        out.append(({"engine": "LAMMPS", "law": "brake, fastest input, MPI ranks", "threads": ranks,
                     "input": f"brake-{ranks}"}, of_lammps_brake))

    def of_yade(st, law, threads, options=()):
        return lambda: yade(st, law, threads, steps, options)
    # the impacts' step: the whole step on arrays, its stability watch inside it as the runs have it
    array_step = ("--array-step", "--probe", str(STABILITY_PERIOD))
    one = [(ARRAY_STEP_ROW, brake_state, array_step),
           ("elastic, array step", hertz_state, array_step),
           ("brake", brake_state, ()), ("brake, YADE's own step (Ig2_*_ScGeom, NewtonIntegrator)", brake_state,
                                        ("--standard-step",)),
           ("elastic", hertz_state, ()), ("mindlin", hertz_state, ()),
           ("brake, verletDist 0.25 R_min", brake_state, ("--verlet", "0.25")),
           ("brake, verletDist 1 R_min", brake_state, ("--verlet", "1.0")),
           # the stability watch of the impact probe: every step against every STABILITY_PERIOD steps
           ("brake + probe, watch every 1", brake_state, ("--probe", "1")),
           (f"brake + probe, watch every {STABILITY_PERIOD}", brake_state, ("--probe", str(STABILITY_PERIOD)))]
    for label, st, options in one:
        law = label.split(",")[0].split(" ")[0]
        out.append(({"engine": "YADE", "law": label, "threads": 1}, of_yade(st, law, 1, options)))
    for law, st in (("brake", brake_state), ("elastic", hertz_state), ("mindlin", hertz_state)):
        out.append(({"engine": "YADE", "law": law, "threads": 2}, of_yade(st, law, 2)))
    return out


def table_rows(configs, results):
    """One row per configuration: its fastest round (by wall time), the spread of its rounds, the
    fastest by CPU time, and its engines' shares and interaction counts from the fastest round."""
    rows = []
    for (row, _), mine in zip(configs, results):
        fastest = max(mine, key=lambda m: m["steps_per_s"])
        slowest = min(m["steps_per_s"] for m in mine)
        # one column for the integrator, lean (SphereNewtonIntegrator, a NewtonIntegrator) or YADE's
        engine_s = {k.replace("SphereNewtonIntegrator", "NewtonIntegrator"): v for k, v in fastest["engine_s"].items()}
        total = sum(engine_s.values())
        rows.append({**row, "steps_per_s": fastest["steps_per_s"],
                     "steps_per_cpu_s": max(m["steps_per_cpu_s"] for m in mine),
                     "spread": (fastest["steps_per_s"] - slowest) / fastest["steps_per_s"],
                     "visited": fastest.get("visited"), "contacts": fastest.get("contacts"),
                     **{f"share_{k}": v / total for k, v in engine_s.items()}})
    return pd.DataFrame(rows)


def brake_ratio(table, cores, law="brake") -> float:
    """LAMMPS's Brake steps/s over YADE's (the row of `law`) on `cores` ranks or threads, in this run."""
    lammps = table[(table.engine == "LAMMPS") & (table["input"] == f"brake-{cores}")].steps_per_s.iloc[0]
    yade = table[(table.engine == "YADE") & (table.law == law) & (table.threads == cores)].steps_per_s.iloc[0]
    return float(lammps / yade)


def markdown(table, a, agree, rec, profiles):
    base = table[table["input"] == BASELINE].iloc[0]
    shares = [c for c in table.columns if c.startswith("share_")]
    lines = [f"Throughput, full channel (1375 granules), P0 = 102 kPa, u_p = 10 m/s, dt = 1e-7 s, {a.steps} steps",
             f"(each the fastest of {a.repeats} interleaved rounds; spread: (fastest - slowest) / fastest of wall time)",
             f"(/ LAMMPS: against LAMMPS's fastest input, {base.steps_per_s:.0f} steps/s of wall time and "
             f"{base.steps_per_cpu_s:.0f} of CPU time; CPU time is less disturbed by the machine's other jobs, "
             f"and means nothing for 2 threads; NewtonIntegrator: the lean step's SphereNewtonIntegrator but "
             f"in YADE's own step)", "",
             "LAMMPS inputs against the cross-check's, kinetic energy step by step over "
             f"{a.steps} steps (17 digits):", "", "| input | largest relative KE difference | dangerous builds |",
             "|---|---|---|"]
    lines += [f"| {LAMMPS_INPUTS[name][0]} | {diff:.1e} | {dangerous} |" for name, (diff, dangerous) in agree.items()]
    lines += ["", "| engine | law | threads | steps/s | spread | steps/s of CPU | granule-steps/s | / LAMMPS | "
              "/ LAMMPS, CPU | visited / contacts | " + " | ".join(s[6:] for s in shares) + " |",
              "|" + "---|" * (10 + len(shares))]
    for _, r in table.iterrows():
        visits = "" if pd.isna(r.visited) else f"{r.visited:.0f} / {r.contacts:.0f}"
        cpu_ratio = f"{r.cpu_ratio_to_lammps:.2f}" if r.threads == 1 else ""
        lines.append(f"| {r.engine} | {r.law} | {r.threads} | {r.steps_per_s:.0f} | {r.spread:.0%} | "
                     f"{r.steps_per_cpu_s:.0f} | {r.granule_steps_per_s:.3g} | {r.ratio_to_lammps:.2f} | {cpu_ratio} | "
                     f"{visits} | " + " | ".join("" if pd.isna(r[s]) else f"{r[s]:.0%}" for s in shares) + " |")
    lines += ["", "Brake's law, LAMMPS against YADE on the same state and cores (LAMMPS / YADE, steps/s of wall time): "
              + ", ".join(f"{n} core(s) {brake_ratio(table, n):.2f}" for n in (1, 2))
              + f"; against the array step on one core {brake_ratio(table, 1, ARRAY_STEP_ROW):.2f}."]
    lines += ["", f"One record ({rec['contacts']} contacts): {rec['record_s'] * 1e3:.2f} ms = "
              f"{rec['record_s'] / rec['step_s']:.1f} steps; reading every contact's arrays and counting in numpy "
              f"instead: {rec['record_numpy_contacts_s'] * 1e3:.2f} ms = {rec['record_numpy_contacts_s'] / rec['step_s']:.1f} "
              f"steps (a step: {rec['step_s'] * 1e3:.3f} ms, with the probe)."]
    if all(profiles.values()):
        lean, standard = profiles["lean"], profiles["standard"]
        step_total = {k: 1 - p[STARTUP] for k, p in profiles.items()}
        lines += ["", f"Where a Brake step goes (perf samples of {4 * a.steps} steps, 1 thread, with the probe; "
                  "'of the step': start-up excluded):", "",
                  "| function group | lean step | of the step | YADE's own step | of the step |", "|---|---|---|---|---|"]
        lines += [f"| {g} | {lean[g]:.0%} | {'' if g == STARTUP else format(lean[g] / step_total['lean'], '.0%')} | "
                  f"{standard[g]:.0%} | {'' if g == STARTUP else format(standard[g] / step_total['standard'], '.0%')} |"
                  for g in lean]
    return "\n".join(lines) + "\n"


def main(argv=None):
    p = argparse.ArgumentParser(prog="python3 -m benchmarks.throughput", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--steps", type=int, default=5000)
    p.add_argument("--repeats", type=int, default=3,
                   help="rounds over all configurations, interleaved; each keeps its fastest (this machine is noisy)")
    a = p.parse_args(argv)
    hertz_state, brake_state = state("hertz"), state("brake")
    configs = measurements(hertz_state, brake_state, a.steps)
    results = [[] for _ in configs]  # per configuration, the measurements of every round
    for round_ in range(a.repeats):
        print(f"throughput: round {round_ + 1} of {a.repeats}", flush=True)
        for (_, measure), mine in zip(configs, results):
            mine.append(measure())
    table = table_rows(configs, results)
    base = table[table["input"] == BASELINE].iloc[0]
    table["granule_steps_per_s"] = table.steps_per_s * 1375
    table["ratio_to_lammps"] = table.steps_per_s / base.steps_per_s
    table["cpu_ratio_to_lammps"] = table.steps_per_cpu_s / base.steps_per_cpu_s
    agree = lammps_energies_agree(hertz_state, a.steps)
    rec = record_cost(brake_state)
    profiles = {"lean": profile(brake_state, 4 * a.steps), "standard": profile(brake_state, 4 * a.steps,
                                                                               ("--standard-step",))}
    out = WORK / "results" / "benchmark"
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "throughput.csv", table.to_csv(index=False))
    text = markdown(table, a, agree, rec, profiles)
    atomic_write_text(out / "throughput.md", text)
    print(text)


if __name__ == "__main__":
    main()
