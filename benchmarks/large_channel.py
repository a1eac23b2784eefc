"""One scene past one core: a channel of 16 times the study's area (1.6 m x 16 m, 22,000 granules),
jammed by the project, impacted in YADE (one thread) and in LAMMPS with Brake's law over 1 and 2 MPI
ranks (strong scaling), every run read by the same analysis (fronts, v_s, energies).
Writes results/benchmark/large_channel.{csv,md,png}.

    python3 -m benchmarks.large_channel [--width 1.6] [--length 16] [--u_p 10] [--ranks 1 2]

The step and recording of the impact are those of campaigns/default.toml's band of u_p.
"""

import argparse
import json
import os
import subprocess
import time
import tomllib
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from crosscheck import lammps_run  # noqa: E402
from postprocess.run.measures import analyse, front_positions  # noqa: E402
from postprocess.run.records import RunDirectory  # noqa: E402
from protocol.params import Channel, ImpactParams, JamParams  # noqa: E402
from protocol.store import ROOT, WORK, atomic_path, atomic_write_text, versions  # noqa: E402

YADE = ROOT / "bin" / "yade"
BASE = Channel()
QUANTITIES = ("v_s", "v_s_arrival", "W", "dEp_over_W", "dynamic_pressure", "N_nc", "yielded_fraction")


def band_of(u_p: float) -> tuple[float, float]:
    """(dt, record_interval) of the band of campaigns/default.toml that holds u_p."""
    for band in tomllib.loads((ROOT / "campaigns" / "default.toml").read_text())["grid"]:
        if u_p in band["u_p"]:
            return band["dt"], band["record_interval"]
    raise SystemExit(f"large_channel: u_p = {u_p:g} m/s is in no band of campaigns/default.toml")


def yade(args) -> float:
    """bin/yade -n -j1 -x yade_scripts/run.py args; its wall time (s)."""
    t0 = time.perf_counter()
    subprocess.run([str(YADE), "-n", "-j1", "-x", "yade_scripts/run.py", *map(str, args)], cwd=ROOT, check=True,
                   stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def lammps_twins(ydir: Path, ranks_list, rows: list[dict]) -> list[dict]:
    """The LAMMPS twin of the YADE run ydir over each number of ranks, beside it."""
    for ranks in ranks_list:
        print(f"large_channel: LAMMPS over {ranks} rank(s)", flush=True)
        ldir = ydir.with_name(f"{ydir.name}~engine=lammps~ranks={ranks}")
        t0 = time.perf_counter()
        lammps_run.twin(ydir, ldir, launcher=lammps_run.mpirun(ranks))
        rows.append({"engine": "LAMMPS", "ranks": ranks, "process_s": time.perf_counter() - t0, "directory": ldir})
    return rows


def runs(a, work: Path) -> list[dict]:
    if a.yade_run:
        manifest = json.loads((Path(json.loads((a.yade_run / "params.json").read_text())["state_dir"])
                               / "manifest.json").read_text())
        row = {"engine": "YADE", "ranks": 1, "process_s": None, "jam_s": manifest["report"].get("minimisation_time_s"),
               "directory": a.yade_run}
        return lammps_twins(a.yade_run, a.ranks, [row])
    channel = Channel(width=a.width, length=a.length,
                      n_granules=round(BASE.n_granules * a.width * a.length / (BASE.width * BASE.length)))
    jam = JamParams(P0=a.P0, law=a.law, channel=channel)
    dt, record_interval = band_of(a.u_p)
    impact = ImpactParams(u_p=a.u_p, dt=dt, record_interval=record_interval)
    options = ["--P0", a.P0, "--law", a.law, "--width", a.width, "--length", a.length, "--n_granules",
               channel.n_granules, "--states", work / "states", "--runs", work / "runs"]
    print(f"large_channel: jamming {a.width:g} m x {a.length:g} m, {channel.n_granules} granules", flush=True)
    jam_s = yade([*options, "--jam_only"])
    print("large_channel: the YADE impact", flush=True)
    yade_s = yade([*options, "--u_p", a.u_p, "--dt", dt, "--record_interval", record_interval])
    ydir = work / "runs" / impact.key(jam.key)
    rows = [{"engine": "YADE", "ranks": 1, "process_s": yade_s, "jam_s": jam_s, "directory": ydir}]
    return lammps_twins(ydir, a.ranks, rows)


def table(rows) -> pd.DataFrame:
    out = []
    for r in rows:
        row, summary = analyse(r["directory"]), json.loads((r["directory"] / "summary.json").read_text())
        granules = len(RunDirectory(r["directory"]).radius)
        out.append({**{k: v for k, v in r.items() if k != "directory"}, "granules": granules,
                    "steps": summary["steps"], "wall_time_s": summary["wall_time_s"],
                    "steps_per_s": summary["steps_per_s"],
                    "granule_steps_per_s": summary["steps_per_s"] * granules,
                    **{q: row.get(q) for q in QUANTITIES}, "directory": str(r["directory"])})
    t = pd.DataFrame(out)
    one = t[(t.engine == "LAMMPS") & (t.ranks == 1)]
    if len(one):
        t["speedup_vs_lammps_1_rank"] = float(one.wall_time_s.iloc[0]) / t.wall_time_s
    return t


def figure(t: pd.DataFrame, out: Path):
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
    for r in t.itertuples():
        run = RunDirectory(Path(r.directory))
        name = f"{r.engine}" + (f", {r.ranks} rank(s)" if r.engine == "LAMMPS" else "")
        ls = "-" if r.engine == "YADE" else "--"
        left.plot(run.series["t"] * 1e3, front_positions(run)[:, 0], ls, label=name)
        right.plot(run.series["t"] * 1e3, run.series["F_piston"] / 1e3, ls, lw=0.7, label=name)
    left.set(xlabel="t (ms)", ylabel="front x (m), lowest threshold", title="the front")
    right.set(xlabel="t (ms)", ylabel="piston force (kN)", title="the piston force")
    left.legend(fontsize=8)
    right.legend(fontsize=8)
    fig.tight_layout()
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)


def report(t: pd.DataFrame, out: Path) -> str:
    yade_run = RunDirectory(Path(t[t.engine == "YADE"].directory.iloc[0]))
    params, imp = yade_run.params, yade_run.params["impact"]
    ch = params["state"]["channel"]
    jam_s = t.jam_s.dropna()
    lines = [f"# A channel of {ch['width']:g} m x {ch['length']:g} m ({int(t.granules.iloc[0])} granules)", "",
             f"{params['law']}, P0 = {params['state']['P0'] / 1e3:g} kPa (jammed by the {params['state']['method']} method"
             + (f", minimisation {jam_s.iloc[0]:.0f} s on one core" if len(jam_s) else "") + f"), u_p = {imp['u_p']:g} m/s, "
             f"dt = {imp['dt']:g} s, recorded every {imp['record_interval']:g} s. Machine: {os.cpu_count()} cores; "
             f"versions {json.dumps(versions())}. `python3 -m benchmarks.large_channel`, {time.strftime('%Y-%m-%d')}.", "",
             "| engine | ranks | wall time (s) | steps/s | granule-steps/s | vs LAMMPS 1 rank | " + " | ".join(QUANTITIES) + " |",
             "|---|---|---|---|---|---|" + "---|" * len(QUANTITIES)]
    for r in t.itertuples():
        cells = [f"{getattr(r, q):.5g}" if getattr(r, q) is not None else "—" for q in QUANTITIES]
        lines.append(f"| {r.engine} | {r.ranks} | {r.wall_time_s:.0f} | {r.steps_per_s:.0f} | {r.granule_steps_per_s:.3g} | "
                     f"{getattr(r, 'speedup_vs_lammps_1_rank', float('nan')):.2f}x | " + " | ".join(cells) + " |")
    lines += ["", "![fronts and piston force](large_channel.png)", ""]
    return "\n".join(lines)


def main(argv=None):
    p = argparse.ArgumentParser(prog="python3 -m benchmarks.large_channel", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--width", type=float, default=1.6)
    p.add_argument("--length", type=float, default=16.0)
    p.add_argument("--P0", type=float, default=102e3)
    p.add_argument("--law", default="brake", choices=["hertz", "brake"])
    p.add_argument("--u_p", type=float, default=10.0)
    p.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    p.add_argument("--out", type=Path, default=WORK / "results" / "benchmark")
    p.add_argument("--yade_run", type=Path, help="a finished YADE run of the large channel: only its LAMMPS twins are run")
    a = p.parse_args(argv)
    lammps_run.require_lammps("large_channel")
    a.out.mkdir(parents=True, exist_ok=True)
    t = table(runs(a, WORK))
    atomic_write_text(a.out / "large_channel.csv", t.to_csv(index=False))
    figure(t, a.out / "large_channel.png")
    atomic_write_text(a.out / "large_channel.md", report(t, a.out))
    print(f"large_channel: {a.out / 'large_channel.md'}")


if __name__ == "__main__":
    main()
