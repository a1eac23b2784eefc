"""Campaign files: a grid of P0 x u_p x law x seed, expanded into jammed states and runs.

    python3 -m campaigns.grid make NAME        write build/campaigns/NAME.mk (one make target per run)
    python3 -m campaigns.grid table NAME       the same runs as a yade-batch parameter table
    python3 -m campaigns.grid slurm NAME       a SLURM job-array script (jammed states first)
    python3 -m campaigns.grid progress NAME    runs done, running, left, and the time left

A campaign is campaigns/NAME.toml: lists P0 (Pa), u_p (m/s), law, seed; the impact options of
yade_scripts.params.IMPACT_OPTIONS (dt, dt_safety, record_interval in s, ...), each a value or a
list to sweep; a [channel] table with yade_scripts.packing.Channel's fields. [[grid]] tables make
the campaign a union of grids, each overriding the keys above it (a sweep of dt beside one of the
recording interval, say). Everything a run depends on is in its request file (build/campaigns/NAME/KEY.json): its
parameters and the hash of the code that decides its numbers. The file changes only when one of
them does, so make reruns exactly the runs whose parameters or code changed.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import sys
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

from yade_scripts.packing import Channel
from yade_scripts.params import IMPACT_OPTIONS, ImpactParams, JamParams
from yade_scripts.provenance import ROOT, RUN_SOURCES, WORK, atomic_write_text, sources_hash



@dataclass(frozen=True)
class Run:
    jam: JamParams
    impact: ImpactParams

    @property
    def state_key(self) -> str:
        return self.jam.key

    @property
    def key(self) -> str:
        return self.impact.key(self.jam.key)

    def args(self) -> list[str]:
        """Command-line arguments of yade_scripts/run.py for this run."""
        ch = dataclasses.asdict(self.jam.channel)
        values = {"P0": self.jam.P0, "law": self.jam.law, **ch,
                  **{k: getattr(self.impact, k) for k in ("u_p", *IMPACT_OPTIONS)}}
        return [item for k, v in values.items() for item in (f"--{k}", repr(v) if isinstance(v, float) else str(v))]

    def request(self) -> dict:
        """Everything the run depends on, the code included: a change to any of it reruns the run."""
        return {"jam": self.jam.as_dict(), "impact": dataclasses.asdict(self.impact),
                "code": sources_hash(RUN_SOURCES)}


@dataclass(frozen=True)
class Campaign:
    name: str
    description: str
    runs: tuple[Run, ...]

    @property
    def states(self) -> dict[str, Run]:
        """One run per jammed state (the first), keyed by state."""
        out: dict[str, Run] = {}
        for run in self.runs:
            out.setdefault(run.state_key, run)
        return out


def load(name_or_path) -> Campaign:
    path = Path(name_or_path)
    if not path.suffix:
        path = ROOT / "campaigns" / f"{name_or_path}.toml"
    if not path.exists():
        raise FileNotFoundError(f"no campaign file {path}")
    spec = tomllib.loads(path.read_text())
    # [[grid]] tables: sub-grids whose keys override the top level; the campaign is their union
    grids = [{**{k: v for k, v in spec.items() if k != "grid"}, **g} for g in spec.get("grid", [{}])]
    runs: dict[str, Run] = {}
    for grid in grids:
        for run in _expand(grid):
            if runs.setdefault(run.key, run) != run:  # the same run in two grids is fine
                raise ValueError(f"{path}: two grid points give the same run key {run.key}")
    return Campaign(path.stem, spec.get("description", ""), tuple(runs.values()))


def _listed(value) -> list:
    return value if isinstance(value, list) else [value]


def _expand(grid: dict) -> list[Run]:
    """The product of one grid's lists: P0, law, seed, u_p and any impact option given as a list."""
    channel = Channel(**grid.get("channel", {}), seed=0)
    options = [k for k in IMPACT_OPTIONS if k in grid]
    kinds = {f.name: f.type for f in dataclasses.fields(ImpactParams)}
    runs = []
    for P0, law, seed, u_p, *values in itertools.product(
            grid["P0"], grid["law"], grid["seed"], grid["u_p"], *(_listed(grid[k]) for k in options)):
        jam = JamParams(P0=float(P0), law=law, channel=dataclasses.replace(channel, seed=int(seed)))
        extra = {k: (bool(v) if kinds[k] in (bool, "bool") else float(v)) for k, v in zip(options, values)}
        runs.append(Run(jam, ImpactParams(u_p=float(u_p), **extra)))
    return runs


def write_requests(campaign: Campaign, build: Path) -> Path:
    """Request files, rewritten only when their content changes (their mtime drives make)."""
    directory = build / "campaigns" / campaign.name
    directory.mkdir(parents=True, exist_ok=True)
    for run in campaign.runs:
        path = directory / f"{run.key}.json"
        text = json.dumps(run.request(), indent=2, sort_keys=True) + "\n"
        if not path.exists() or path.read_text() != text:
            atomic_write_text(path, text)
    return directory


def make_rules(campaign: Campaign, build: Path) -> str:
    """A Makefile fragment: one target per run, each after its jammed state and its request."""
    write_requests(campaign, build)
    logs = f"$(WORK)/build/campaigns/{campaign.name}"

    def mk(path):  # '=' would make a rule line an assignment: spell it $(E)
        return path.replace("=", "$(E)")

    lines = [f"# Generated by `python3 -m campaigns.grid make {campaign.name}`; do not edit.",
             "E := =",
             "CAMPAIGN_RUNS := " + " ".join(mk(f"$(WORK)/runs/{r.key}/summary.json") for r in campaign.runs), ""]
    states = campaign.states
    for key, run in states.items():
        log = mk(f"{logs}/{key}.jam.log")
        # a Brake state starts from the elastic state of its packing: jam that first (in parallel
        # with other pressures) rather than wait for it on its lock
        elastic = dataclasses.replace(run.jam, law="hertz").key
        after = mk(f" $(WORK)/states/{elastic}/manifest.json") if run.jam.law == "brake" and elastic in states else ""
        lines += [mk(f"$(WORK)/states/{key}/manifest.json") + ":" + after,
                  f"\t@$(YADE) -n -j1 -x yade_scripts/run.py --jam_only {' '.join(run.args())} "
                  f"--states $(WORK)/states > '{log}' 2>&1 || {{ tail -20 '{log}'; exit 1; }}",
                  f"\t@echo 'jammed  {mk(key)}'", ""]
    for run in campaign.runs:
        # exit 2 is a run that stopped as blown up: its summary says so, and it counts as done
        lines += [mk(f"$(WORK)/runs/{run.key}/summary.json: $(WORK)/states/{run.state_key}/manifest.json "
                     f"{logs}/{run.key}.json"),
                  f"\t@$(YADE) -n -j1 -x yade_scripts/run.py {' '.join(run.args())} --states $(WORK)/states "
                  f"--runs $(WORK)/runs > /dev/null 2>&1; rc=$$?; [ $$rc -eq 0 ] || [ $$rc -eq 2 ] "
                  f"|| {{ echo 'FAILED  {mk(run.key)} (see its log.txt)'; exit 1; }}",
                  f"\t@$(PYTHON) -m campaigns.grid progress {campaign.name} --line", ""]
    return "\n".join(lines) + "\n"


def batch_table(campaign: Campaign) -> str:
    """A yade-batch table: one line per run, columns named as yade_scripts/run.py's options."""
    if not campaign.runs:
        return ""
    names = [a[2:] for a in campaign.runs[0].args()[::2]]
    rows = [" ".join(["description", *names])]
    for run in campaign.runs:
        values = run.args()[1::2]
        rows.append(" ".join([run.key.replace("~", "_"), *(v if _is_literal(v) else repr(v) for v in values)]))
    return "\n".join(rows) + "\n"


def _is_literal(text: str) -> bool:
    """A number or a boolean: written bare in a yade-batch table (which evaluates its cells)."""
    if text in ("True", "False"):
        return True
    try:
        float(text)
        return True
    except ValueError:
        return False


def slurm_script(campaign: Campaign, yade="bin/yade") -> str:
    """A bash script that submits one array task per jammed state, then one per run, the runs
    depending on the jams (sbatch --dependency=afterok)."""
    states = list(campaign.states.values())
    state_lines = "\n".join(f"  [{i}]=\"{' '.join(r.args())}\"" for i, r in enumerate(states))
    run_lines = "\n".join(f"  [{i}]=\"{' '.join(r.args())}\"" for i, r in enumerate(campaign.runs))
    return f"""#!/bin/bash
# SLURM submission of campaign '{campaign.name}': {len(states)} jammed states, then {len(campaign.runs)} runs.
# Generated by `python3 -m campaigns.grid slurm {campaign.name}`. Run it from the project root.
set -euo pipefail
cat > build/slurm-{campaign.name}-jam.sh <<'JOB'
#!/bin/bash
#SBATCH --job-name={campaign.name}-jam
#SBATCH --array=0-{len(states) - 1}
#SBATCH --cpus-per-task=1
#SBATCH --output=build/slurm-{campaign.name}-jam-%a.log
declare -A ARGS=(
{state_lines}
)
exec {yade} -n -j1 -x yade_scripts/run.py --jam_only ${{ARGS[$SLURM_ARRAY_TASK_ID]}} --states states
JOB
cat > build/slurm-{campaign.name}-run.sh <<'JOB'
#!/bin/bash
#SBATCH --job-name={campaign.name}-run
#SBATCH --array=0-{len(campaign.runs) - 1}
#SBATCH --cpus-per-task=1
#SBATCH --output=build/slurm-{campaign.name}-run-%a.log
declare -A ARGS=(
{run_lines}
)
{yade} -n -j1 -x yade_scripts/run.py ${{ARGS[$SLURM_ARRAY_TASK_ID]}} --states states --runs runs
rc=$?; [ $rc -eq 0 ] || [ $rc -eq 2 ]
JOB
jam=$(sbatch --parsable build/slurm-{campaign.name}-jam.sh)
sbatch --dependency=afterok:$jam build/slurm-{campaign.name}-run.sh
"""


def progress(campaign: Campaign, runs_dir: Path, jobs: int = 2) -> dict:
    done, running, walls = 0, 0, []
    now = time.time()
    requests = runs_dir.parent / "build" / "campaigns" / campaign.name
    for run in campaign.runs:
        d = runs_dir / run.key
        summary, request = d / "summary.json", requests / f"{run.key}.json"
        # done: a summary newer than the run's request (an older one is from other parameters or code)
        if summary.exists() and (not request.exists() or summary.stat().st_mtime >= request.stat().st_mtime):
            done += 1
            walls.append(json.loads(summary.read_text()).get("wall_time_s") or 0.0)
        elif (d / "log.txt").exists() and now - (d / "log.txt").stat().st_mtime < 120:
            running += 1
    left = len(campaign.runs) - done
    mean = sum(walls) / len(walls) if walls else None
    return {"done": done, "running": running, "left": left, "total": len(campaign.runs),
            "eta_s": None if mean is None else mean * left / max(1, jobs)}


def main(argv=None):
    p = argparse.ArgumentParser(prog="python3 -m campaigns.grid", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("command", choices=("make", "table", "slurm", "progress"))
    p.add_argument("campaign")
    p.add_argument("--line", action="store_true", help="progress as one line")
    p.add_argument("--jobs", type=int, default=2)
    a = p.parse_args(argv)
    campaign = load(a.campaign)
    build = WORK / "build"
    if a.command == "make":
        out = build / "campaigns" / f"{campaign.name}.mk"
        atomic_write_text(out, make_rules(campaign, build))
        print(out)
    elif a.command == "table":
        sys.stdout.write(batch_table(campaign))
    elif a.command == "slurm":
        sys.stdout.write(slurm_script(campaign))
    else:
        pr = progress(campaign, WORK / "runs", a.jobs)
        eta = "?" if pr["eta_s"] is None else f"{pr['eta_s'] / 60:.1f} min"
        text = (f"campaign {campaign.name}: {pr['done']}/{pr['total']} runs done, {pr['running']} running, "
                f"{pr['left']} left, about {eta} to go")
        print(text if a.line else json.dumps(pr))


if __name__ == "__main__":
    main()
