"""python3 -m postprocess all NAME: summary table, figures and report of campaign NAME."""

import argparse

from campaigns.grid import load
from postprocess.figures import all_figures
from postprocess.report import write_report
from postprocess.summarise import summarise
from yade_scripts.provenance import WORK


def main(argv=None):
    p = argparse.ArgumentParser(prog="python3 -m postprocess", description=__doc__)
    p.add_argument("command", choices=("all", "summary"))
    p.add_argument("campaign")
    p.add_argument("--runs", default=str(WORK / "runs"))
    p.add_argument("--states", default=str(WORK / "states"))
    p.add_argument("--out", default=None, help="default: results/NAME")
    a = p.parse_args(argv)
    from pathlib import Path
    campaign = load(a.campaign)
    out = Path(a.out) if a.out else WORK / "results" / campaign.name
    table = summarise(campaign, Path(a.runs), Path(a.states), out)
    print(f"postprocess: {out / 'summary.csv'} ({len(table)} runs)")
    if a.command == "all":
        figures = all_figures(table, Path(a.runs), Path(a.states), out)
        report = write_report(campaign, table, figures, out)
        print(f"postprocess: {len(figures) // 2} figures and {report}")


if __name__ == "__main__":
    main()
