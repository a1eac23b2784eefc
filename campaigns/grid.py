"""Campaign files: a grid of P0 x u_p x law x seed, expanded into jammed states and runs.

    python3 -m campaigns.grid make NAME        write build/campaigns/NAME.mk (one make target per run)
    python3 -m campaigns.grid table NAME       the same runs as a yade-batch parameter table
    python3 -m campaigns.grid progress NAME    runs done, running, left, and the time left
(SLURM job scripts and their submission: campaigns/slurm.py, `make slurm`.)

A campaign is campaigns/NAME.toml: lists P0 (Pa), u_p (m/s), law, seed, and optionally jam (the
jamming methods, default ["hydrostatic"]) and material (a file of contact_law/materials named
without .json, or a list of them to sweep; default "brass260"); the impact options of
protocol.params.IMPACT_OPTIONS (dt, dt_safety, record_interval in s, ...), each a value or a
list to sweep; a [channel] table with protocol.params.Channel's fields. [[grid]] tables make
the campaign a union of grids, each overriding the keys above it (a sweep of dt beside one of the
recording interval, say). Everything a run depends on is in its request file (build/campaigns/NAME/KEY.json): its
parameters and the hash of the code that decides its numbers. The file changes only when one of
them does, so make reruns exactly the runs whose parameters or code changed.
"""

from __future__ import annotations

import argparse
import dataclasses
import fcntl
import itertools
import json
import math
import os
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

from contact_law import Material
from protocol.params import IMPACT_OPTIONS, Channel, ImpactParams, JamParams
from protocol.store import run_is_done, run_request, state_is_done
from protocol.rules import EXIT_CODES
from protocol.store import ROOT, WORK, DiskFull, atomic_write_text

#: The lists a grid sweeps (each must be a list, even of one value).
SWEPT = ("P0", "law", "seed", "u_p")
#: Every key a campaign file may hold at its top level or in a [[grid]] table.
#: Lists a grid may sweep, with their value when absent: the jamming method (protocol.params.JAM_METHODS).
OPTIONAL_SWEPT = {"jam": [JamParams.method]}
#: The material of the granules and walls: one name, or a list of them to sweep (protocol.params.JamParams).
MATERIAL = "material"
KEYS = set(SWEPT) | set(OPTIONAL_SWEPT) | set(IMPACT_OPTIONS) | {MATERIAL, "channel", "description", "grid"}


def _field_types(cls) -> dict[str, str]:
    return {f.name: getattr(f.type, "__name__", f.type) for f in dataclasses.fields(cls)}


#: The type of each value a campaign file holds, as the parameter classes declare it: "int",
#: "float", "bool" or "str" (the [channel] table's are Channel's; its seed is swept at the top level).
TYPES = {"P0": "float", "law": "str", "jam": "str", "seed": "int", "description": "str",
         **{k: _field_types(ImpactParams)[k] for k in ("u_p", *IMPACT_OPTIONS)}}
CHANNEL_TYPES = {k: v for k, v in _field_types(Channel).items() if k != "seed"}
#: Numbers that may be 0 (a seed, a fixed step, a channel of small granules only); every other
#: number is a pressure, a speed, a time, a length, a fraction of a diameter or a count, and > 0.
#: The parameter classes judge the ranges beyond the sign (u_p at most 150 m/s, dt_safety < 1, ...).
MAY_BE_ZERO = {"seed", "dt_safety", "big_fraction"}


class CampaignError(ValueError):
    """A campaign file that cannot be run; the message names the file and the key."""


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
        """Command-line arguments of yade_scripts/run.py for this run (group_args: for several)."""
        ch = dataclasses.asdict(self.jam.channel)
        values = {"P0": self.jam.P0, "law": self.jam.law, "jam": self.jam.method, "material": self.jam.material, **ch,
                  **{k: getattr(self.impact, k) for k in ("u_p", *IMPACT_OPTIONS)}}
        return [item for k, v in values.items() for item in (f"--{k}", repr(v) if isinstance(v, float) else str(v))]

    def request(self) -> dict:
        """Everything the run depends on, the code included: a change to any of it reruns the run."""
        return run_request(self.jam, self.impact)


def group_args(runs: list[Run]) -> list[str]:
    """run.py's arguments for runs of one state: each option once if the runs share its value,
    else once per run (u_p always per run)."""
    per_run = [run.args() for run in runs]
    out = []
    for i in range(0, len(per_run[0]), 2):
        name, values = per_run[0][i], [args[i + 1] for args in per_run]
        out += [name, *(values if name == "--u_p" or len(set(values)) > 1 else values[:1])]
    return out


def by_state(runs) -> dict[str, list[Run]]:
    """Runs grouped by their jammed state, in the order the states first appear."""
    out: dict[str, list[Run]] = {}
    for run in runs:
        out.setdefault(run.state_key, []).append(run)
    return out


@dataclass(frozen=True)
class Campaign:
    name: str
    description: str
    runs: tuple[Run, ...]

    @property
    def groups(self) -> dict[str, list[Run]]:
        """The runs of each state, made by one process (a process's start and exit cost about
        what an impact does), keyed by state."""
        return by_state(self.runs)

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
    try:
        spec = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as error:
        raise CampaignError(f"{path}: not a valid TOML file: {error}") from None
    # [[grid]] tables: sub-grids whose keys override the top level; the campaign is their union
    sub_grids = spec.get("grid", [{}])
    if not (isinstance(sub_grids, list) and all(isinstance(g, dict) for g in sub_grids)):
        raise CampaignError(f"{path}: 'grid' must be a list of [[grid]] tables")
    places = [f"[[grid]] {i + 1}: " for i in range(len(sub_grids))] if "grid" in spec else [""]
    for where, table in [("", spec)] + list(zip(places, sub_grids)):
        _check_keys(path, where, table)
        _check_values(path, where, table)
    grids = [{**{k: v for k, v in spec.items() if k != "grid"}, **g} for g in sub_grids]
    runs: dict[str, Run] = {}
    for where, grid in zip(places, grids):
        missing = [k for k in SWEPT if k not in grid]
        if missing:
            raise CampaignError(f"{path}: {where}missing key {', '.join(repr(k) for k in missing)} "
                                f"(each of {', '.join(SWEPT)} is a list)")
        try:
            expanded = _expand(grid)
        except (TypeError, ValueError) as error:  # the parameter classes name the attribute
            raise CampaignError(f"{path}: {where}{error}") from None
        for run in expanded:
            if runs.setdefault(run.key, run) != run:  # the same run in two grids is fine
                raise CampaignError(f"{path}: two grid points give the same run key {run.key}")
    return Campaign(path.stem, spec.get("description", ""), tuple(runs.values()))


def _check_keys(path: Path, where: str, table: dict):
    """Unknown keys and scalars where a list is swept are refused, naming the file and the key:
    a misspelt option would otherwise run the campaign with its default."""
    for key, value in table.items():
        if key not in KEYS:
            raise CampaignError(f"{path}: {where}unknown key {key!r} (known: {', '.join(sorted(KEYS - {'grid'}))})")
        if key in (*SWEPT, *OPTIONAL_SWEPT) and not isinstance(value, list):
            raise CampaignError(f"{path}: {where}{key!r} must be a list, e.g. {key} = [{value!r}], got {value!r}")
        if key in (*SWEPT, *OPTIONAL_SWEPT) and not value:
            raise CampaignError(f"{path}: {where}{key!r} is an empty list")
    if MATERIAL in table:
        _check_material(path, where, table[MATERIAL])
    channel = table.get("channel", {})
    if not isinstance(channel, dict):
        raise CampaignError(f"{path}: {where}'channel' must be a [channel] table")
    fields = {f.name for f in dataclasses.fields(Channel)} - {"seed"}
    for key in channel:
        if key not in fields:
            raise CampaignError(f"{path}: {where}unknown key {key!r} in [channel] (known: {', '.join(sorted(fields))})")


def _check_material(path: Path, where: str, value):
    """A material name, or a non-empty list of them, each a valid file of contact_law/materials."""
    names = _listed(value)
    if not names or not all(isinstance(name, str) for name in names):
        raise CampaignError(f"{path}: {where}{MATERIAL!r} must name a file of contact_law/materials "
                            f"(e.g. {MATERIAL} = \"{JamParams.material}\") or list such names, got {value!r}")
    for name in names:
        try:
            Material.named(name)
        except ValueError as error:  # names the material's file and its field
            raise CampaignError(f"{path}: {where}{MATERIAL!r}: {error}") from None


def _check_values(path: Path, where: str, table: dict):
    """Each value of a table of the right type and sign, refused naming the file, the key and the
    value: `seed = [1.5]` would run seed 1, `u_p = [true]` 1 m/s, and nan or a negative length
    would reach the scene."""
    for key, value in table.items():
        if key in TYPES:
            for item in _listed(value):
                _check_value(path, f"{where}{key!r}", item, TYPES[key], key in MAY_BE_ZERO)
    channel = table.get("channel", {})
    for key, value in channel.items():
        _check_value(path, f"{where}{key!r} in [channel]", value, CHANNEL_TYPES[key], key in MAY_BE_ZERO)


def _check_value(path: Path, name: str, value, kind: str, may_be_zero: bool):
    if kind == "str":
        ok, wanted = isinstance(value, str), "a string"
    elif kind == "bool":
        ok, wanted = isinstance(value, bool), "true or false"
    else:  # an integer is no float here (1.5 is no seed) and a boolean is no number
        types = (int,) if kind == "int" else (int, float)
        ok = (isinstance(value, types) and not isinstance(value, bool) and math.isfinite(value)
              and (value >= 0 if may_be_zero else value > 0))
        wanted = ("an integer" if kind == "int" else "a finite number") + (" >= 0" if may_be_zero else " > 0")
    if not ok:
        raise CampaignError(f"{path}: {name} must be {wanted}, got {value!r}")


def _listed(value) -> list:
    return value if isinstance(value, list) else [value]


def _expand(grid: dict) -> list[Run]:
    """The product of one grid's lists: P0, law, seed, u_p, jam, material and any impact option given as a list."""
    channel = Channel(**{k: _as(CHANNEL_TYPES[k], v) for k, v in grid.get("channel", {}).items()}, seed=0)
    options = [k for k in IMPACT_OPTIONS if k in grid]
    runs = []
    for P0, law, seed, u_p, method, material, *values in itertools.product(
            grid["P0"], grid["law"], grid["seed"], grid["u_p"], grid.get("jam", OPTIONAL_SWEPT["jam"]),
            _listed(grid.get(MATERIAL, JamParams.material)), *(_listed(grid[k]) for k in options)):
        jam = JamParams(P0=float(P0), law=law, channel=dataclasses.replace(channel, seed=seed),
                        method=method, material=material)
        extra = {k: _as(TYPES[k], v) for k, v in zip(options, values)}
        runs.append(Run(jam, ImpactParams(u_p=float(u_p), **extra)))
    return runs


def _as(kind: str, value):
    """A checked value as its declared type: a float field's 4 is 4.0, as on run.py's command line."""
    return float(value) if kind == "float" else value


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


def make_rules(campaign: Campaign, build: Path, runs_dir: Path | None = None) -> str:
    """A Makefile fragment: one target per run, each after its request, the runs of a group
    (Campaign.groups) and their jammed state made together by one grouped rule, one YADE process
    (a Brake group after the elastic state its state starts from). A run
    that is not done by content (its recorded request differs from the campaign's: made by hand
    with other options, by other code, or interrupted) is phony, so make reruns its group whatever
    the file times say (run.py reuses the group's finished runs). Every run's summary and state's
    manifest is precious: make never deletes one (.DELETE_ON_ERROR deletes the targets a failed
    recipe touched, every file of a grouped rule, and an interrupted make those being made), so
    the runs a group finished before one failed, or before Ctrl-C, are kept. Each job's output
    goes to a log beside the requests, named on failure."""
    write_requests(campaign, build)
    runs_dir = runs_dir or WORK / "runs"
    logs = f"$(WORK)/build/campaigns/{campaign.name}"

    def mk(path):  # '=' would make a rule line an assignment: spell it $(E)
        return path.replace("=", "$(E)")

    def target(run):
        return mk(f"$(WORK)/runs/{run.key}/summary.json")

    def manifest(state_key):
        return mk(f"$(WORK)/states/{state_key}/manifest.json")

    stale = [run for run in campaign.runs if not run_is_done(runs_dir / run.key, run.request())]
    states = campaign.states
    lines = [f"# Generated by `python3 -m campaigns.grid make {campaign.name}`; do not edit.",
             "E := =",
             "CAMPAIGN_RUNS := " + " ".join(target(r) for r in campaign.runs),
             ".PHONY: " + " ".join(target(r) for r in stale),
             ".PRECIOUS: " + " ".join([target(r) for r in campaign.runs] + [manifest(k) for k in states]), ""]
    # a run without numbers still counts as done: its line (run.py prints "UNSTABLE  <key>") is shown
    codes = {code: status for status, code in EXIT_CODES.items() if code}
    no_numbers = "|".join(status.upper() for status in codes.values())
    for key, group in campaign.groups.items():
        log = mk(f"{logs}/{key}.log")
        requests = " ".join(mk(f"{logs}/{run.key}.json") for run in group)
        # the group's process jams its state when it is missing (a YADE start less per state); a
        # Brake state starts from the elastic state of its packing, made by that state's group
        jam = group[0].jam
        elastic = dataclasses.replace(jam, law="hertz").key
        after = " " + manifest(elastic) if jam.law == "brake" and elastic in states else ""
        lines += [" ".join(target(run) for run in group) + " " + manifest(key) + " &:" + after + " " + requests,
                  f"\t@$(YADE) -n -j1 -x yade_scripts/run.py {' '.join(group_args(group))} --states $(WORK)/states "
                  f"--runs $(WORK)/runs > '{log}' 2>&1; rc=$$?; case $$rc in 0|{'|'.join(map(str, codes))}) "
                  f"awk -v path='{log}' '/^({no_numbers})  / {{ print $$0 \" (no numbers; log: \" path \")\" }}' '{log}' ;; "
                  f"*) tail -20 '{log}'; echo 'FAILED  {mk(key)} (exit '$$rc'; log: {log})'; exit 1 ;; esac",
                  progress_recipe(campaign), ""]
    return "\n".join(lines) + "\n"


#: Seconds between two progress lines while a campaign runs: a line reads every run's record
#: (0.6 s of CPU for the paper grid's 700), which after every run took a sixth of the campaign.
PROGRESS_EVERY_S = 15


def progress_recipe(campaign: Campaign) -> str:
    """The line after a run: the progress, unless one was printed less than PROGRESS_EVERY_S ago
    (judged in the shell, by a stamp's age, before any Python starts)."""
    stamp = f"$(WORK)/build/campaigns/{campaign.name}.progress"
    return (f"\t@if [ -z \"$$(find '{stamp}' -newermt '-{PROGRESS_EVERY_S} seconds' 2>/dev/null)\" ]; then "
            f"touch '{stamp}'; $(PYTHON) -m campaigns.grid progress {campaign.name} --line --jobs $(JOBS); fi")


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


#: Estimated cost of a state not yet built, before any state of the campaign has been timed (s):
#: about what a full-channel state costs (hydrostatic jam, elastic 6-9 s, the Brake switch 3-7 s).
STATE_COST_GUESS = 10.0


def _locked(lock: Path) -> bool:
    """A lock file held by a running process (run.py and jam.py hold theirs while they work)."""
    if not lock.exists():
        return False
    with open(lock) as f:
        try:
            fcntl.flock(f, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return True
        fcntl.flock(f, fcntl.LOCK_UN)
    return False


def progress(campaign: Campaign, runs_dir: Path, jobs: int, states_dir: Path | None = None) -> dict:
    """Runs and states done, running (their lock is held) and left, and the time left: the runs
    and states left at the mean cost of those done (a guess for states before any is done), on
    `jobs` parallel jobs."""
    states_dir = states_dir or runs_dir.parent / "states"
    done, running, walls = 0, [], []
    for run in campaign.runs:
        d = runs_dir / run.key
        if run_is_done(d, run.request()):
            done += 1
            walls.append(json.loads((d / "summary.json").read_text()).get("wall_time_s") or 0.0)
        elif _locked(d / ".lock"):
            running.append(run.key)
    states_left, jamming, state_walls = 0, [], []
    for key, run in campaign.states.items():
        if state_is_done(states_dir / key, run.jam):
            state_walls.append(json.loads((states_dir / key / "manifest.json").read_text())["report"]["wall_time_s"])
        else:
            states_left += 1
            if _locked(states_dir / key / ".lock"):
                jamming.append(key)
    left = len(campaign.runs) - done
    run_cost = sum(walls) / len(walls) if walls else None
    state_cost = sum(state_walls) / len(state_walls) if state_walls else STATE_COST_GUESS
    eta = None if run_cost is None and left else ((run_cost or 0.0) * left + state_cost * states_left) / max(1, jobs)
    return {"done": done, "running": running, "left": left, "total": len(campaign.runs),
            "states_left": states_left, "jamming": jamming, "jobs": jobs, "eta_s": eta}


def progress_line(campaign: Campaign, pr: dict) -> str:
    eta = "?" if pr["eta_s"] is None else f"{pr['eta_s'] / 60:.1f} min"
    text = (f"campaign {campaign.name}: {pr['done']}/{pr['total']} runs done, {len(pr['running'])} running, "
            f"{pr['left']} left, {pr['states_left']} states to jam; about {eta} to go on {pr['jobs']} jobs")
    now = [f"jamming {k}" for k in pr["jamming"]] + [f"running {k}" for k in pr["running"]]
    return text + "".join(f"\n  {line}" for line in now)


def main(argv=None):
    p = argparse.ArgumentParser(prog="python3 -m campaigns.grid", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("command", choices=("make", "table", "progress"))
    p.add_argument("campaign")
    p.add_argument("--line", action="store_true", help="progress as one line")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="parallel jobs (make's JOBS)")
    a = p.parse_args(argv)
    try:
        campaign = load(a.campaign)
    except (CampaignError, FileNotFoundError) as error:
        print(f"campaign: {error}", file=sys.stderr)
        return 1
    build = WORK / "build"
    if a.command == "make":
        out = build / "campaigns" / f"{campaign.name}.mk"
        try:
            atomic_write_text(out, make_rules(campaign, build))
        except DiskFull as error:  # the rules or a request file
            print(f"campaign: {error}", file=sys.stderr)
            return 1
        print(out)
    elif a.command == "table":
        sys.stdout.write(batch_table(campaign))
    else:
        pr = progress(campaign, WORK / "runs", a.jobs)
        print(progress_line(campaign, pr) if a.line else json.dumps(pr))


if __name__ == "__main__":
    sys.exit(main())
