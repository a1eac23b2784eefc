"""Jamming a full channel (1,375 granules), the two methods side by side in one run, at 25, 102 and
350 kPa: the isotropic method of the states made before December 2026 (scipy's L-BFGS-B on numpy's
energy, one strain for both wall pairs) and the hydrostatic one (the compiled L-BFGS on the
enthalpy, each wall pair at P0). For each: the P0 reached, sigma_yy / sigma_xx, the residual force,
minimisations, energy evaluations and the minimisation's wall time on one core. Then the whole
state by the default (hydrostatic) method through YADE, as a campaign makes it (fill, jam, YADE
relaxation, switch to Brake, save): wall time of the process and of its parts. Then the cost
against the channel's size (default method, P0 = 102 kPa, one core): the fill and each of the
jam's minimisations (time, energy evaluations, time per evaluation) for channels of 1,375 to
22,000 granules in proportion to their area, and the exponent of time against N (the default
method's jam of 22,000 granules alone takes about an hour on an idle core: --sizes to choose).
Writes results/benchmark/jamming.{csv,md} and jamming_size.csv.

    python3 -m benchmarks.jamming [--pressures 25e3,102e3,350e3] [--seed 1] [--sizes 0.4x4,0.8x4]
    python3 -m benchmarks.jamming --pressures "" --sizes 0.4x4,0.8x4,1.6x4 --size_methods hydrostatic
"""

import argparse
import json
import os
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from contact_law import Material
from yade_scripts import packing as pk
from protocol.params import JAM_METHODS, JamParams
from protocol.store import ROOT, WORK, atomic_write_text, versions


def minimisation(P0: float, method: str, seed: int) -> dict:
    fill = pk.random_fill(pk.Channel(seed=seed))
    t0 = time.perf_counter()
    _, report = pk.jam(fill, Material.brass260(), P0, log=lambda _: None, method=method)
    return {"P0_target": P0, "method": method, "seed": seed, "P0": report["P0"],
            "stress_ratio": report["sigma_yy"] / report["sigma_xx"],
            "residual_force_N": report["residual_force"], "force_tol_N": pk.FORCE_TOLERANCE * P0 * pk.Channel().stress_depth**2,
            "minimisations": report["minimisations"], "evaluations": report["evaluations"],
            "area_fraction": report["area_fraction"], "wall_time_s": time.perf_counter() - t0}


def whole_state(P0: float, seed: int) -> dict:
    """A Brake state from nothing through YADE (its elastic state first), one thread."""
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        subprocess.run([str(ROOT / "bin" / "yade"), "-n", "-j1", "-x", "yade_scripts/run.py", "--jam_only",
                        "--P0", repr(P0), "--law", "brake", "--seed", str(seed), "--states", tmp],
                       cwd=ROOT, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        wall = time.perf_counter() - t0
        manifest = json.loads((Path(tmp) / JamParams(P0, "hertz", channel=pk.Channel(seed=seed)).key / "manifest.json").read_text())
        elastic = manifest["report"]
        brake = json.loads((Path(tmp) / JamParams(P0, "brake", channel=pk.Channel(seed=seed)).key / "manifest.json").read_text())["report"]
    return {"P0_target": P0, "seed": seed, "process_wall_time_s": wall,
            "minimisation_s": elastic["minimisation_time_s"],
            "elastic_state_s": elastic["wall_time_s"], "brake_switch_s": brake["wall_time_s"],
            "elastic_relax_steps": elastic["elastic"]["relax_steps"],
            "brake_relax_steps": brake["brake"]["relax_steps"],
            "P0_elastic": elastic["elastic"]["P0"], "stress_ratio_elastic": elastic["elastic"]["stress_ratio"],
            "P0_brake": brake["brake"]["P0"], "stress_ratio_brake": brake["brake"]["stress_ratio"],
            "KE_brake_J": brake["brake"]["KE"], "yade": manifest["versions"]["yade"]}


#: (width, length) in m of the size sweep: the study's channel, 2x and 4x as wide, then 2x and 4x as long
SIZES = "0.4x4,0.8x4,1.6x4,1.6x8,1.6x16"
SIZE_P0 = 102e3  # Pa


def sized_channel(width: float, length: float, seed: int) -> pk.Channel:
    """Granules in proportion to the area: the study's 1,375 on 0.4 m x 4 m."""
    base = pk.Channel()
    n = round(base.n_granules * width * length / (base.width * base.length))
    return pk.Channel(width=width, length=length, n_granules=n, seed=seed)


def size_cost(width: float, length: float, seed: int, method: str) -> dict:
    """The fill and the jam of one channel at SIZE_P0 by method, each minimisation timed on its own (the jam's
    calls of packing.minimise_compiled recorded as they pass: the jam itself is not touched)."""
    channel = sized_channel(width, length, seed)
    t0 = time.perf_counter()
    fill = pk.random_fill(channel)
    t_fill = time.perf_counter() - t0
    stages, compiled = [], pk.minimise_compiled

    def recorded(*args, **kwargs):
        t = time.perf_counter()
        residual, evals = compiled(*args, **kwargs)
        stages.append((kwargs.get("P_box", 0.0), time.perf_counter() - t, evals))
        return residual, evals

    pk.minimise_compiled = recorded
    try:
        t1 = time.perf_counter()
        _, report = pk.jam(fill, Material.brass260(), SIZE_P0, log=lambda _: None, method=method)
        t_jam = time.perf_counter() - t1
    finally:
        pk.minimise_compiled = compiled
    row = {"method": method, "width_m": width, "length_m": length, "n_granules": channel.n_granules, "fill_s": t_fill,
           "minimisation_s": t_jam, "jam_s": t_fill + t_jam, "evaluations": report["evaluations"],
           "ms_per_evaluation": 1e3 * sum(s[1] for s in stages) / report["evaluations"],
           "area_fraction": report["area_fraction"], "contacts_per_granule": 2 * report["contacts"] / channel.n_granules,
           "stress_ratio": report["sigma_yy"] / report["sigma_xx"], "P0": report["P0"]}
    row["segments"] = report.get("segments", 1)
    pieces = stages[:-1] if row["segments"] > 1 else stages  # the pieces' minimisations summed, the whole's apart
    for P in sorted({P for P, _, _ in pieces}):
        name = "walls_fixed" if P == 0 else f"{P / 1e3:g}kPa"
        mine = [s for s in pieces if s[0] == P]
        row.update({f"{name}_s": sum(s[1] for s in mine), f"{name}_evaluations": sum(s[2] for s in mine)})
    if row["segments"] > 1:
        row.update(whole_s=stages[-1][1], whole_evaluations=stages[-1][2])
    return row


def exponent(n, y) -> float:
    """The slope of log y against log n (least squares)."""
    return float(np.polyfit(np.log(n), np.log(y), 1)[0])


def size_section(sizes: pd.DataFrame) -> str:
    lines = []
    for method, rows in sizes.groupby("method", sort=False):
        n = rows.n_granules
        if len(rows) < 2:
            continue
        slopes = {q: exponent(n, rows[q]) for q in ("jam_s", "minimisation_s", "evaluations", "ms_per_evaluation")}
        lines.append(f"- {method} ({n.min()} to {n.max()} granules, least squares on log-log): jam time "
                     f"{slopes['jam_s']:.2f}, minimisation {slopes['minimisation_s']:.2f}, energy evaluations "
                     f"{slopes['evaluations']:.2f}, time per evaluation {slopes['ms_per_evaluation']:.2f}")
    return (f"## Cost against the channel's size (P0 = {SIZE_P0 / 1e3:g} kPa)\n\n"
            f"{markdown(sizes.fillna(0))}\n\nExponents of N:\n\n" + "\n".join(lines) + "\n")


def markdown(table: pd.DataFrame) -> str:
    cells = [[f"{v:.5g}" if isinstance(v, float) else str(v) for v in row] for row in table.itertuples(index=False)]
    return "\n".join(["| " + " | ".join(table.columns) + " |", "|" + "---|" * len(table.columns)]
                     + ["| " + " | ".join(row) + " |" for row in cells])


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--pressures", default="25e3,102e3,350e3")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--sizes", default=SIZES, help='channels "WxL" (m) of the size sweep, "" for none')
    p.add_argument("--size_methods", default=JAM_METHODS[0], help="jamming methods of the size sweep")
    a = p.parse_args(argv)
    pressures = [float(v) for v in a.pressures.split(",") if v]
    sizes = [tuple(float(x) for x in v.split("x")) for v in a.sizes.split(",") if v]
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    t0 = time.perf_counter()  # numba's compilation, or the load of its cache, is paid once per process
    pk.jam(pk.random_fill(pk.Channel(width=0.4, length=0.8, n_granules=275, seed=1)), Material.brass260(),
           1e5, log=lambda _: None)
    warm_up = time.perf_counter() - t0
    out = WORK / "results" / "benchmark"
    out.mkdir(parents=True, exist_ok=True)
    v = versions()
    sections = []
    if pressures:
        text, v["yade"] = methods_sections(pressures, a.seed, out)
        sections.append(text)
    if sizes:
        rows = []
        for method in a.size_methods.split(","):
            for width, length in sizes:
                rows.append(size_cost(width, length, a.seed, method))
                print(" ".join(f"{k} {x:.6g}" if isinstance(x, float) else f"{k} {x}" for k, x in rows[-1].items()), flush=True)
        table = pd.DataFrame(rows)
        atomic_write_text(out / "jamming_size.csv", table.to_csv(index=False))
        sections.append(size_section(table))
    text = (f"# Jamming: the isotropic (old) and hydrostatic (new) methods, and the cost against size\n\n"
            f"Seed {a.seed}, one core, in one run (yade {v.get('yade', 'not run')}, git {v['git']}). "
            f"Force tolerance 1e-7 P0 D^2; the compiled minimiser's compilation or cache load "
            f"({warm_up:.1f} s in this run) is paid once per process and not counted.\n\n"
            + "\n".join(sections))
    atomic_write_text(out / "jamming.md", text)
    print(text)


def methods_sections(pressures, seed, out) -> tuple[str, str]:
    """Both methods on the study's channel, then the whole Brake state through YADE; writes
    jamming.csv and returns the sections' text and the YADE version the processes reported."""
    rows = []
    for P0 in pressures:
        for method in ("isotropic", "hydrostatic"):
            rows.append(minimisation(P0, method, seed))
            print(" ".join(f"{k} {v:.6g}" if isinstance(v, float) else f"{k} {v}" for k, v in rows[-1].items()), flush=True)
    table = pd.DataFrame(rows)
    states = pd.DataFrame([whole_state(P0, seed) for P0 in pressures])
    old = table[table.method == "isotropic"].set_index("P0_target")
    new = table[table.method == "hydrostatic"].set_index("P0_target")
    speedup = (old.wall_time_s / new.wall_time_s).rename("speed-up")
    atomic_write_text(out / "jamming.csv", table.to_csv(index=False))
    yade = states.yade.iloc[0]
    states = states.drop(columns="yade")
    text = (f"## The minimisation (1,375 granules)\n\n{markdown(table)}\n\n"
            f"Speed-up of the hydrostatic method: "
            + ", ".join(f"{P0 / 1e3:g} kPa {s:.1f}x" for P0, s in speedup.items())
            + f"\n\n## The whole Brake state through YADE (fill, jam, relaxation, switch, save)\n\n"
            f"{markdown(states)}\n")
    return text, yade


if __name__ == "__main__":
    main()
