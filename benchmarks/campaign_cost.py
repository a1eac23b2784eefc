"""A campaign at its own settings against the same grid at the study's (dt = 1e-7 s), in one run:
the wall time of each (jammed states built once beforehand, timed apart) and, run by run, the
errors of the campaign's setting against the study's.

    python3 -m benchmarks.campaign_cost [--campaign default] [--jobs 2]

Both sets of runs go to build/campaign_cost/NAME/ (fresh each time); states are those of the
campaign (states/). Writes results/NAME/campaign_cost.{csv,md}.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shutil
import subprocess
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pandas as pd

from benchmarks.accuracy import at_time
from campaigns.grid import Run, by_state, group_args, load
from postprocess.run.measures import UNUSABLE, analyse
from postprocess.run.records import RunDirectory
from protocol import study
from protocol.store import ROOT, WORK, atomic_write_text
from protocol.rules import EXIT_CODES

STUDY = dict(dt=study.DT, dt_safety=0.0, record_interval=study.RECORD_INTERVAL)


def execute(runs: list[Run], runs_dir, states_dir, jobs: int, jam_only=False) -> float:
    """Run them `jobs` processes at a time, one process per state as make campaign does; returns
    the wall time (s)."""
    def one(group: list[Run]):
        cmd = [str(ROOT / "bin" / "yade"), "-n", "-j1", "-x", "yade_scripts/run.py", *group_args(group),
               "--states", str(states_dir), "--runs", str(runs_dir)] + (["--jam_only"] if jam_only else [])
        rc = subprocess.run(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode
        if rc not in set(EXIT_CODES.values()):  # a run that ended unstable or blown-up still took its time
            raise RuntimeError(f"{group[0].state_key}: yade_scripts/run.py exited {rc}")
    t0 = time.perf_counter()
    with ThreadPoolExecutor(jobs) as pool:
        list(pool.map(one, by_state(runs).values()))
    return time.perf_counter() - t0


def markdown(name, table, first, t_jam, walls, n_states, jobs) -> str:
    """The report: the wall times at both settings, the speed-up, the largest errors and a row per
    run of `table` (campaign_cost.csv's rows); first: the campaign's first ImpactParams."""
    errs = [c for c in table.columns if c.startswith("err_")]
    lines = [f"# Campaign `{name}` at its setting against the study's, {len(table)} runs, {jobs} jobs", "",
             f"Jammed states ({n_states}), built once for both: {t_jam:.0f} s.", "",
             "| setting | dt (s) | record interval (s) | wall time (s) |", "|---|---|---|---|",
             f"| campaign | {'auto ' + format(first.dt_safety, 'g') if first.dt_safety else format(first.dt, 'g')} | "
             f"{first.record_interval:g} | {walls['campaign']:.0f} |",
             f"| study | {study.DT:g} | {study.RECORD_INTERVAL:g} | {walls['study']:.0f} |", "",
             f"Speed-up of the runs: **{walls['study'] / walls['campaign']:.1f}x**. Largest errors against the "
             "study's setting over the grid: " + ", ".join(f"{c[4:]} {table[c].max():.2%}" for c in errs) + ".", "",
             "| law | P0 (kPa) | u_p (m/s) | status | wall (s) | study wall (s) | " + " | ".join(c[4:] for c in errs) + " |",
             "|---" * (6 + len(errs)) + "|"]
    for r in table.itertuples():
        lines.append(f"| {r.law} | {r.P0 / 1e3:g} | {r.u_p:g} | {r.status} | {r.wall_s:.1f} | {r.study_wall_s:.1f} | "
                     + " | ".join("" if pd.isna(getattr(r, c)) else f"{getattr(r, c):.2%}" for c in errs) + " |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    p = argparse.ArgumentParser(prog="python3 -m benchmarks.campaign_cost", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--campaign", default="default")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--compare-only", action="store_true",
                   help="compare the runs of the last invocation again (after a change to the analysis)")
    a = p.parse_args(argv)
    campaign = load(a.campaign)
    states = WORK / "states"
    # elastic states first: a Brake state starts from its elastic one
    ordered = sorted(campaign.states.values(), key=lambda r: r.jam.law != "hertz")
    own = list(campaign.runs)
    at_study = [dataclasses.replace(r, impact=dataclasses.replace(r.impact, **STUDY)) for r in own]
    base = WORK / "build" / "campaign_cost" / campaign.name
    timing = base / "timing.json"
    if a.compare_only:
        if not timing.exists():
            p.error(f"--compare-only: no earlier run to compare ({timing} is missing); run without it first")
        recorded = json.loads(timing.read_text())
        t_jam, walls = recorded["jam_s"], recorded["walls"]
    else:
        t_jam = execute(ordered, WORK / "build", states, a.jobs, jam_only=True)
        shutil.rmtree(base, ignore_errors=True)
        walls = {}
        for name, runs in (("campaign", own), ("study", at_study)):
            print(f"campaign_cost: {len(runs)} runs at the {name}'s setting ...", flush=True)
            walls[name] = execute(runs, base / name, states, a.jobs)
        atomic_write_text(timing, json.dumps({"jam_s": t_jam, "walls": walls}))
    rows = []
    for mine, ref in zip(own, at_study):
        m, r = RunDirectory(base / "campaign" / mine.key), RunDirectory(base / "study" / ref.key)
        row = {"law": mine.jam.law, "P0": mine.jam.P0, "u_p": mine.impact.u_p, "status": m.summary["status"],
               "study_status": r.summary["status"], "wall_s": m.summary["wall_time_s"],
               "study_wall_s": r.summary["wall_time_s"]}
        if row["status"] not in UNUSABLE and row["study_status"] not in UNUSABLE:
            am, ar = analyse(m.directory), analyse(r.directory)
            t_star = min(am["t_end"], ar["t_end"])
            xm, xr = at_time(m, t_star), at_time(r, t_star)
            row.update(err_v_s=abs(am["v_s"] / ar["v_s"] - 1) if np.isfinite(ar["v_s"]) else np.nan,
                       err_dEp_over_W=abs(xm["dEp_over_W"] / xr["dEp_over_W"] - 1) if mine.jam.law == "brake" else np.nan,
                       err_p_dyn=abs(xm["p_dyn"] / xr["p_dyn"] - 1), err_balance=abs(xm["balance"] - xr["balance"]))
        rows.append(row)
    table = pd.DataFrame(rows)
    out = WORK / "results" / campaign.name
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "campaign_cost.csv", table.to_csv(index=False))
    text = markdown(campaign.name, table, own[0].impact, t_jam, walls, len(ordered), a.jobs)
    atomic_write_text(out / "campaign_cost.md", text)
    print(text)


if __name__ == "__main__":
    main()
