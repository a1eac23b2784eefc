"""make crosscheck: YADE against LAMMPS, both laws, and the plugin's elastic law against YADE's own
Hertz law.

    python3 -m crosscheck [--law hertz brake] [--P0 102e3 212e3] [--u_p 0.8 10 70] [--dt_study 2]

For each law, P0 and u_p: the YADE run (reused from runs/ when it is done with the same parameters
and code), the same impact in LAMMPS from the same jammed state (reused when made from that YADE run
by the same LAMMPS build), and every quantity of the analysis in both. Where a difference is above
0.1%, the case is run again in both engines with the step halved, --dt_study times, to show whether
the difference closes as dt falls. Writes results/crosscheck/comparison.csv, dt_study.csv, report.md
and overlaid plots; on the jammed state, the plugin's contact forces against YADE's Hertz-Mindlin.
"""

import argparse
import json
import subprocess
from pathlib import Path

import pandas as pd

from crosscheck import lammps_run
from crosscheck.compare import ABSOLUTE, compare, compare_quantities
from crosscheck.report import overlay, write_report
from protocol.params import Channel, ImpactParams, JamParams
from protocol.store import ROOT, WORK, atomic_write_text, run_is_done, run_request

YADE = ROOT / "bin" / "yade"
#: a relative difference above this between the engines calls for the dt study
DT_STUDY_ABOVE = 1e-3


def yade_run(jam: JamParams, impact: ImpactParams, work: Path) -> Path:
    """The YADE run of (jam, impact): reused only when it is done with the same parameters and
    code (the campaigns' rule), run otherwise."""
    directory = work / "runs" / impact.key(jam.key)
    if not run_is_done(directory, run_request(jam, impact)):
        ch = jam.channel
        args = ["--P0", jam.P0, "--law", jam.law, "--u_p", impact.u_p, "--dt", impact.dt,
                "--record_interval", impact.record_interval, "--far_zone", impact.far_zone,
                "--n_granules", ch.n_granules, "--width", ch.width, "--length", ch.length, "--seed", ch.seed,
                "--states", work / "states", "--runs", work / "runs"]
        subprocess.run([str(YADE), "-n", "-j1", "-x", "yade_scripts/run.py", *map(str, args)], cwd=ROOT,
                       check=True, stdout=subprocess.DEVNULL)
    return directory


def case(law, P0, u_p, dt, channel: Channel, a, work):
    jam = JamParams(P0=P0, law=law, channel=channel)
    impact = ImpactParams(u_p=u_p, dt=dt, record_interval=a.record_interval, far_zone=a.far_zone)
    ydir = yade_run(jam, impact, work)
    return ydir, lammps_run.twin(ydir, ydir.with_name(f"{ydir.name}~engine=lammps"))  # beside it, out of git


def main(argv=None):
    p = argparse.ArgumentParser(prog="python3 -m crosscheck", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--law", nargs="+", default=["hertz", "brake"], choices=["hertz", "brake"])
    p.add_argument("--P0", type=float, nargs="+", default=[102e3, 212e3])
    p.add_argument("--u_p", type=float, nargs="+", default=[0.8, 10.0, 70.0])
    p.add_argument("--dt_study", type=int, default=2, help="halvings of dt where the engines differ (0: none)")
    channel = Channel()  # defaults of the study, written once in the parameter classes
    for name in ("n_granules", "width", "length", "seed"):
        p.add_argument(f"--{name}", type=type(getattr(channel, name)), default=getattr(channel, name))
    for name in ("record_interval", "far_zone"):
        p.add_argument(f"--{name}", type=float, default=getattr(ImpactParams, name))
    p.add_argument("--out", default=None, help="default: results/crosscheck")
    a = p.parse_args(argv)
    lammps_run.require_lammps("crosscheck")
    if not YADE.exists():
        raise SystemExit(f"crosscheck: YADE is not set up ({YADE.relative_to(ROOT)} is missing): run `make setup`")
    work = WORK
    out = Path(a.out) if a.out else work / "results" / "crosscheck"
    out.mkdir(parents=True, exist_ok=True)
    channel = Channel(width=a.width, length=a.length, n_granules=a.n_granules, seed=a.seed)
    rows, dt_rows, pairs = [], [], []
    for law in a.law:
        for P0 in a.P0:
            for u_p in a.u_p:
                ydir, ldir = case(law, P0, u_p, ImpactParams.dt, channel, a, work)
                print(f"crosscheck: {law}, P0 = {P0:g} Pa, u_p = {u_p:g} m/s")
                found = compare_quantities(ydir, ldir)
                rows += [{"law": law, "P0": P0, "u_p": u_p, "dt": ImpactParams.dt, **r} for r in found]
                pairs.append((ydir, ldir, {"law": law, "P0": P0, **compare(ydir, ldir)}))
                worst = max(abs(r["rel_diff"]) for r in found
                            if r["rel_diff"] == r["rel_diff"] and r["quantity"] not in ABSOLUTE)
                dt = ImpactParams.dt
                for _ in range(a.dt_study if worst > DT_STUDY_ABOVE else 0):
                    dt /= 2
                    y2, l2 = case(law, P0, u_p, dt, channel, a, work)
                    dt_rows += [{"law": law, "P0": P0, "u_p": u_p, "dt": dt, **r} for r in compare_quantities(y2, l2)]
    table = pd.DataFrame(rows)
    atomic_write_text(out / "comparison.csv", table.to_csv(index=False))
    dt_table = pd.DataFrame(dt_rows)
    atomic_write_text(out / "dt_study.csv", dt_table.to_csv(index=False))
    overlay([(y, l) for y, l, _ in pairs], out / "overlay.png")
    state_dir = Path(json.loads((pairs[0][0] / "params.json").read_text())["state_dir"])
    hertz_json = out / "plugin_vs_yade_hertz.json"
    subprocess.run([str(YADE), "-n", "-j1", "-x", "crosscheck/yade_hertz.py", str(state_dir), str(hertz_json)],
                   cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
    write_report(out, table, dt_table, [c for _, _, c in pairs], json.loads(hertz_json.read_text()),
                 lammps_version=json.loads((pairs[0][1] / "params.json").read_text())["lammps"])
    print(f"crosscheck: {out / 'report.md'}")


if __name__ == "__main__":
    main()
