"""python3 -m postprocess all NAME: summary table, figures and report of campaign NAME.
Also: regime NAME (the weak-to-strong crossover), findings NAME (the findings scorecard, and
width.md for a campaign run at several channel widths),
export RUN_DIR --to ovito|vtk, movie RUN_DIR, movies NAME (each has its own --help).
A bad campaign file or a full disk ends with one line and exit status 1."""

import argparse
import multiprocessing
import os
import sys
from concurrent.futures import ProcessPoolExecutor

from campaigns.grid import CampaignError, load
from postprocess.report import movies
from postprocess.view import export, movie
from protocol.store import WORK, disk_full, no_space


#: commands with options of their own: a run for OVITO or ParaView, its movie, a campaign's movies
VIEWERS = {"export": export.main, "movie": movie.main, "movies": movies.main}


def scorecards(out, states_dir) -> list:
    """The study's findings beside our numbers (findings.md) and, for a campaign run at several
    channel widths, every quantity across them (width.md): the paths written."""
    from postprocess.report.findings_md import write_findings
    from postprocess.report.width_md import write_width
    findings, widths = write_findings(out, states_dir), write_width(out)
    return [findings] + ([widths] if widths is not None else [])


def cli(argv=None) -> int:
    """main(), and a write that found the disk full (or the quota used up) ends with one line
    naming the file and the space left on its file system, exit status 1."""
    try:
        return main(argv) or 0
    except OSError as error:
        if not no_space(error):
            raise
        print(f"postprocess: {disk_full(error, WORK / 'results')}", file=sys.stderr)
        return 1


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] in VIEWERS:
        return VIEWERS[argv[0]](argv[1:])
    p = argparse.ArgumentParser(prog="python3 -m postprocess", description=__doc__)
    p.add_argument("command", choices=("all", "summary", "regime", "findings", *VIEWERS))
    p.add_argument("campaign")
    p.add_argument("--runs", default=str(WORK / "runs"))
    p.add_argument("--states", default=str(WORK / "states"))
    p.add_argument("--out", default=None, help="default: results/NAME")
    p.add_argument("--jobs", type=int, default=len(os.sched_getaffinity(0)),
                   help="processes measuring the runs (default: this machine's cores)")
    a = p.parse_args(argv)
    from pathlib import Path
    # here, not at the top: exporting a run or making its movie needs none of the analysis
    from postprocess.report.figures import all_figures
    from postprocess.report.report import write_report
    from postprocess.campaign.summary import summarise
    try:
        campaign = load(a.campaign)
    except (CampaignError, FileNotFoundError) as error:
        print(f"postprocess: {error}", file=sys.stderr)
        return 1
    out = Path(a.out) if a.out else WORK / "results" / campaign.name
    table = summarise(campaign, Path(a.runs), Path(a.states), out, jobs=a.jobs)
    print(f"postprocess: {out / 'summary.csv'} ({len(table)} runs)")
    if a.command == "findings":
        for path in scorecards(out, Path(a.states)):
            print(f"postprocess: {path}")
    if a.command == "all":  # the scorecards in a second process while the figures are drawn
        with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("fork")) as pool:
            cards = pool.submit(scorecards, out, Path(a.states))
            figures = all_figures(table, Path(a.runs), Path(a.states), out)
            for path in cards.result():
                print(f"postprocess: {path}")
        report = write_report(campaign, table, figures, out)  # it takes in findings.md
        print(f"postprocess: {len(figures) // 2} figures and {report}")
    if a.command == "regime":  # the weak-to-strong crossover: fig_crossover.png/pdf and regime.md
        from postprocess.report.regime import write_regime
        print(f"postprocess: {write_regime(table, Path(a.states), out, campaign.name)}")


if __name__ == "__main__":
    sys.exit(cli())
