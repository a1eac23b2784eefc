"""One run of the study: jam (or reuse the cached state), then the impact. Runs inside YADE.

    bin/yade -n -x yade_scripts/run.py --P0 102e3 --u_p 10 --law brake [options]
    bin/yade-batch table.txt yade_scripts/run.py      (one run per line: columns named as the options)

Writes runs/<key>/ (params.json, series.npz, log.txt, summary.json) and prints the summary line.
Exit status: 0 done, 1 bad input, 2 stopped early (status beyond-law, unstable or blown-up in summary.json).
"""

import argparse
import dataclasses
import json
import os
import sys
from pathlib import Path

from yade_scripts import packing as pk
from yade_scripts.impact import BlowUp, run
from yade_scripts.jam import jammed_state
from yade_scripts.params import IMPACT_OPTIONS, ImpactParams, JamParams

# the defaults are those of the parameter classes, so they are written in one place
DEFAULTS = dict(P0=102e3, u_p=10.0, law=JamParams.law, **dataclasses.asdict(pk.Channel()),
                **{k: getattr(ImpactParams, k) for k in IMPACT_OPTIONS},
                states="states", runs="runs", jam_only=False)


def parse(argv):
    if os.environ.get("YADE_BATCH"):  # yade-batch: parameters from the table line
        from yade import utils
        utils.readParamsFromTable(noTableOk=False, **DEFAULTS)
        from yade.params import table
        return argparse.Namespace(**{k: getattr(table, k) for k in DEFAULTS})
    p = argparse.ArgumentParser(prog="yade_scripts/run.py", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    for name, default in DEFAULTS.items():
        if isinstance(default, bool):  # --flag, or --flag True/False as campaigns write it
            p.add_argument(f"--{name}", type=_boolean, nargs="?", const=True, default=default)
        else:
            p.add_argument(f"--{name}", type=type(default), default=default)
    return p.parse_args(argv)


def _boolean(text):
    if text.lower() in ("1", "true", "yes"):
        return True
    if text.lower() in ("0", "false", "no"):
        return False
    raise argparse.ArgumentTypeError(f"expected True or False, got {text!r}")


def main(argv):
    a = parse(argv)
    try:
        channel = pk.Channel(**{f.name: getattr(a, f.name) for f in dataclasses.fields(pk.Channel)})
        jam_params = JamParams(P0=a.P0, law=a.law, channel=channel)
        impact_params = None if a.jam_only else ImpactParams(
            u_p=a.u_p, **{k: getattr(a, k) for k in IMPACT_OPTIONS})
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
            print(f"run: stopped early: {error}", file=sys.stderr)
            return 2
    print("summary: " + json.dumps(summary, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
