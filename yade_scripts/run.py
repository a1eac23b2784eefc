"""One run of the study: jam (or reuse the cached state), then the impact. Runs inside YADE.

    bin/yade -n -x yade_scripts/run.py --P0 102e3 --u_p 10 --law brake [options]
    bin/yade-batch table.txt yade_scripts/run.py      (one run per line: columns named as the options)

Writes runs/<key>/ (params.json, series.npz, log.txt, summary.json) and prints the summary line.
Exit status: 0 done, 1 bad input, 2 blown up.
"""

import argparse
import json
import os
import sys
from pathlib import Path

from yade_scripts import packing as pk
from yade_scripts.impact import BlowUp, run
from yade_scripts.jam import jammed_state
from yade_scripts.params import ImpactParams, JamParams

DEFAULTS = dict(P0=102e3, u_p=10.0, law="brake", seed=1, n_granules=1375, width=0.4, length=4.0,
                d_small=0.02, d_big=0.04, big_fraction=2 / 3, dt=1e-7, record_interval=1e-5,
                t_max=0.05, far_zone=0.2, overlap_limit=0.25, states="states", runs="runs", jam_only=False)


def parse(argv):
    if os.environ.get("YADE_BATCH"):  # yade-batch: parameters from the table line
        from yade import utils
        utils.readParamsFromTable(noTableOk=False, **DEFAULTS)
        from yade.params import table
        return argparse.Namespace(**{k: getattr(table, k) for k in DEFAULTS})
    p = argparse.ArgumentParser(prog="yade_scripts/run.py", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    for name, default in DEFAULTS.items():
        if isinstance(default, bool):
            p.add_argument(f"--{name}", action="store_true", help="only build the jammed state")
        else:
            p.add_argument(f"--{name}", type=type(default), default=default)
    return p.parse_args(argv)


def main(argv):
    a = parse(argv)
    try:
        channel = pk.Channel(width=a.width, length=a.length, d_small=a.d_small, d_big=a.d_big,
                             n_granules=a.n_granules, big_fraction=a.big_fraction, seed=a.seed)
        jam_params = JamParams(P0=a.P0, law=a.law, channel=channel)
        impact_params = None if a.jam_only else ImpactParams(
            u_p=a.u_p, dt=a.dt, record_interval=a.record_interval, t_max=a.t_max, far_zone=a.far_zone,
            overlap_limit=a.overlap_limit)
    except ValueError as error:  # before any work
        print(f"run: bad input: {error}", file=sys.stderr)
        return 1
    state = jammed_state(jam_params, a.states)
    if impact_params is None:
        print(json.dumps(json.loads((state / "manifest.json").read_text())["report"], default=float))
        return 0
    out = Path(a.runs) / impact_params.key(jam_params.key)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "log.txt", "w") as log_file:
        def log(msg):
            print(msg)
            log_file.write(msg + "\n")
            log_file.flush()
        try:
            summary = run(state, impact_params, out, log)
        except ValueError as error:
            print(f"run: bad input: {error}", file=sys.stderr)
            return 1
        except BlowUp as error:
            print(f"run: blown up: {error}", file=sys.stderr)
            return 2
    print("summary: " + json.dumps(summary, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
