"""Campaigns: the grid, its make rules and yade-batch table, and a two-packing ensemble end to end
(the `smoke` fixture, tests/conftest.py; SLURM: tests/test_slurm.py)."""

import fcntl
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from campaigns.grid import (STATE_COST_GUESS, CampaignError, batch_table, group_args, load, make_rules,
                            progress, progress_line)
from conftest import ROOT
from protocol.params import ImpactParams


def test_default_and_paper_grids():
    default, paper = load("default"), load("paper")
    assert len(paper.runs) == 700 and len(paper.states) == 70  # 7 P0 x 10 u_p x 2 laws x 5 packings
    assert len(default.runs) == 54 and len(default.states) == 18  # 3 P0 x 3 u_p x 2 laws x 3 packings
    # the strong shocks run past the law's quarter-diameter overlap to the same front travel (docs/model.md section 2)
    assert {r.impact.overlap_limit for r in paper.runs + default.runs} == {1.0}
    # one jammed state per (P0, law, seed) serves every u_p
    assert {r.state_key for r in paper.runs if r.jam.P0 == 102e3 and r.jam.law == "brake" and r.jam.channel.seed == 1} == {
        "P0=102kPa~law=brake~seed=1~N=1375~W=0.4m~L=4m~jam=hydrostatic"}
    # one process per state makes its impacts, whatever their steps: 70 of 10 u_p, 18 of 3
    assert {len(g) for g in paper.groups.values()} == {10} and len(paper.groups) == 70
    assert {len(g) for g in default.groups.values()} == {3} and len(default.groups) == 18


def test_one_process_makes_every_run_of_a_state_each_with_its_options(tmp_path):
    spec = tmp_path / "steps.toml"
    spec.write_text('P0 = [100e3]\nu_p = [5.0, 20.0]\nlaw = ["brake"]\nseed = [3]\ndt = [1e-7, 2e-7]\n')
    campaign = load(spec)
    assert len(campaign.runs) == 4 and list(campaign.groups) == list(campaign.states)
    (group,) = campaign.groups.values()
    args = group_args(group)
    assert args[args.index("--u_p") + 1:args.index("--dt")] == ["5.0", "5.0", "20.0", "20.0"]
    assert args[args.index("--dt") + 1:args.index("--dt_safety")] == ["1e-07", "2e-07", "1e-07", "2e-07"]
    assert args[args.index("--dt_safety") + 1:args.index("--record_interval")] == ["0.0"]  # shared: once
    rule = next(line for line in make_rules(campaign, tmp_path / "build", tmp_path / "runs").splitlines() if " &: " in line)
    state = f"$(WORK)/states/{group[0].state_key}/manifest.json".replace("=", "$(E)")
    assert rule.split(" &: ")[0].split() == [f"$(WORK)/runs/{r.key}/summary.json".replace("=", "$(E)") for r in group] + [state]


def test_bad_grid_values_are_refused(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('P0 = [-1e3]\nu_p = [1.0]\nlaw = ["brake"]\nseed = [1]\n')
    with pytest.raises(ValueError, match="P0"):
        load(bad)
    bad.write_text('P0 = [1e5]\nu_p = [500.0]\nlaw = ["brake"]\nseed = [1]\n')
    with pytest.raises(ValueError, match="u_p"):
        load(bad)


def test_sub_grids_make_a_union_with_one_key_per_run(tmp_path):
    spec = tmp_path / "sweep.toml"
    spec.write_text('P0 = [1e5]\nu_p = [1.0, 70.0]\nlaw = ["brake"]\nseed = [1]\ndt = 1e-7\n'
                    '[[grid]]\ndt = [1e-7, 1e-6]\n'
                    '[[grid]]\ndt_safety = [0.5]\nstep = "yade"\n'
                    '[[grid]]\ndt = 1e-6\nrecord_interval = [1e-4]\nfree_rotations = true\nstep = "yade"\n')
    campaign = load(spec)
    keys = [r.key for r in campaign.runs]
    assert len(keys) == 2 * (2 + 1 + 1)  # the 1e-7 run of the first grid is the base of the others
    assert {k.split("~u_p=1mps~")[1] for k in keys if "u_p=1mps" in k} == {
        "dt=1e-07", "dt=1e-06", "dt=auto0.5~step=yade", "dt=1e-06~rec=0.0001~rot=free~step=yade"}
    free = [r for r in campaign.runs if r.impact.free_rotations]
    assert len(free) == 2 and all(r.impact.record_interval == 1e-4 and r.impact.dt == 1e-6 for r in free)
    assert "--free_rotations True" in " ".join(free[0].args())


def test_every_option_that_changes_a_number_changes_the_run_key(tmp_path):
    """t_max, far_zone and overlap_limit were left out of the key: a run made with other values
    shared the campaign run's directory and was taken for it."""
    spec = tmp_path / "options.toml"
    spec.write_text('P0 = [1e5]\nu_p = [1.0]\nlaw = ["brake"]\nseed = [1]\n'
                    '[[grid]]\n[[grid]]\nt_max = [0.01, 0.02]\n[[grid]]\nfar_zone = [0.1]\n'
                    '[[grid]]\noverlap_limit = [0.4]\n')
    keys = [r.key for r in load(spec).runs]
    assert len(keys) == len(set(keys)) == 5
    default = ImpactParams(u_p=1.0)
    assert default.key("S") == "S~u_p=1mps~dt=1e-07"  # the defaults keep the short key
    changed = {ImpactParams(u_p=1.0, **{k: v}).key("S") for k, v in
               (("t_max", 0.01), ("far_zone", 0.1), ("overlap_limit", 0.4), ("energy_tol", 0.1))}
    assert len(changed) == 4 and all(k.startswith("S~u_p=1mps~dt=1e-07~opt=") for k in changed)
    assert ImpactParams(u_p=1.0, t_max=0.01).key("S") == ImpactParams(u_p=1.0, t_max=0.01).key("S")


@pytest.mark.parametrize("text, message", [
    ('law = "brake"\nP0 = [1e5]\nu_p = [1.0]\nseed = [1]\n', "'law' must be a list"),
    ('P0 = 102e3\nlaw = ["brake"]\nu_p = [1.0]\nseed = [1]\n', "'P0' must be a list"),
    ('P0 = [1e5]\nlaw = ["brake"]\nu_p = [1.0]\nseed = [1]\nrecord_intervall = 1e-5\n', "unknown key 'record_intervall'"),
    ('P0 = [1e5]\nlaw = ["brake"]\nu_p = [1.0]\nseed = [1]\n[[grid]]\nd_t = 1e-6\n', "[[grid]] 1: unknown key 'd_t'"),
    ('P0 = [1e5]\nlaw = ["brake"]\nu_p = [1.0]\nseed = [1]\n[channel]\nwidht = 0.4\n', "unknown key 'widht' in [channel]"),
    ('P0 = [1e5]\nlaw = ["brake"]\nu_p = [1.0]\n', "missing key 'seed'"),
    ('P0 = [1e5]\nlaw = ["brake"]\nu_p = ["fast"]\nseed = [1]\n', "'u_p' must be a finite number > 0, got 'fast'"),
    ('P0 = [1e5]\nlaw = ["brake"]\nu_p = [1.0]\nseed = [1.5]\n', "'seed' must be an integer >= 0, got 1.5"),
])
def test_a_bad_campaign_file_gets_one_clear_line_naming_the_file_and_the_key(tmp_path, text, message):
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    with pytest.raises(CampaignError) as error:
        load(bad)
    assert message in str(error.value) and str(bad) in str(error.value)
    proc = subprocess.run([sys.executable, "-m", "campaigns.grid", "make", str(bad)], cwd=ROOT,
                          capture_output=True, text=True, env={**os.environ, "SHOCK_WORKDIR": str(tmp_path)})
    assert proc.returncode == 1 and proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and message in proc.stderr  # one line, no traceback


def campaign_text(channel: str = "", grid: str = "", **top) -> str:
    """A one-run campaign file, its top-level keys (TOML text) replaced or added by `top`."""
    keys = {"P0": "[1e5]", "u_p": "[1.0]", "law": '["brake"]', "seed": "[1]", **top}
    return ("".join(f"{k} = {v}\n" for k, v in keys.items()) + (f"[channel]\n{channel}\n" if channel else "")
            + (f"[[grid]]\n{grid}\n" if grid else ""))


@pytest.mark.parametrize("text, name, bad", [
    # a float where an integer belongs: seed 1 ran, and said nothing
    (campaign_text(seed="[1.5]"), "'seed' must be an integer >= 0", "1.5"),
    (campaign_text(seed="[1, 2.0]"), "'seed' must be an integer >= 0", "2.0"),
    (campaign_text(seed="[-1]"), "'seed' must be an integer >= 0", "-1"),
    (campaign_text(seed="[true]"), "'seed' must be an integer >= 0", "True"),
    (campaign_text(channel="n_granules = 275.5"), "'n_granules' in [channel] must be an integer > 0", "275.5"),
    (campaign_text(channel="n_granules = 0"), "'n_granules' in [channel] must be an integer > 0", "0"),
    (campaign_text(channel="n_granules = -275"), "'n_granules' in [channel] must be an integer > 0", "-275"),
    (campaign_text(channel="n_granules = true"), "'n_granules' in [channel] must be an integer > 0", "True"),
    # a boolean where a number belongs: u_p = [true] ran at 1 m/s
    (campaign_text(u_p="[true]"), "'u_p' must be a finite number > 0", "True"),
    (campaign_text(P0="[false]"), "'P0' must be a finite number > 0", "False"),
    (campaign_text(dt="true"), "'dt' must be a finite number > 0", "True"),
    # not finite: a nan width passed the channel's checks
    (campaign_text(P0="[nan]"), "'P0' must be a finite number > 0", "nan"),
    (campaign_text(u_p="[1.0, inf]"), "'u_p' must be a finite number > 0", "inf"),
    (campaign_text(t_max="inf"), "'t_max' must be a finite number > 0", "inf"),
    (campaign_text(channel="width = nan"), "'width' in [channel] must be a finite number > 0", "nan"),
    (campaign_text(channel="big_fraction = -inf"), "'big_fraction' in [channel] must be a finite number >= 0", "-inf"),
    # negative: a negative far_zone or length reached the scene
    (campaign_text(P0="[-1e3]"), "'P0' must be a finite number > 0", "-1000.0"),
    (campaign_text(u_p="[-5.0]"), "'u_p' must be a finite number > 0", "-5.0"),
    (campaign_text(u_p="[0]"), "'u_p' must be a finite number > 0", "0"),
    (campaign_text(dt="[1e-7, -1e-7]"), "'dt' must be a finite number > 0", "-1e-07"),
    (campaign_text(dt_safety="-0.5"), "'dt_safety' must be a finite number >= 0", "-0.5"),
    (campaign_text(far_zone="-0.1"), "'far_zone' must be a finite number > 0", "-0.1"),
    (campaign_text(channel="length = -0.8"), "'length' in [channel] must be a finite number > 0", "-0.8"),
    # the other kinds
    (campaign_text(free_rotations='"no"'), "'free_rotations' must be true or false", "'no'"),
    (campaign_text(free_rotations="1"), "'free_rotations' must be true or false", "1"),
    (campaign_text(law="[1]"), "'law' must be a string", "1"),
    (campaign_text(description="3"), "'description' must be a string", "3"),
    # in a [[grid]] table: named with its table
    (campaign_text(grid="seed = [3.5]"), "[[grid]] 1: 'seed' must be an integer >= 0", "3.5"),
])
def test_a_bad_value_is_refused_naming_the_file_the_key_and_the_value(tmp_path, text, name, bad):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(CampaignError) as error:
        load(path)
    assert str(error.value) == f"{path}: {name}, got {bad}"


def test_good_values_of_every_kind_are_taken_as_their_type(tmp_path):
    """0 is a seed and a fixed step; an integer is a number (as float as run.py's command line makes it)."""
    path = tmp_path / "good.toml"
    path.write_text(campaign_text(P0="[100000]", seed="[0]", dt_safety="0", free_rotations="true", step='"yade"',
                                  channel="width = 1\nlength = 2\nn_granules = 500"))
    (run,) = load(path).runs
    ch = run.jam.channel
    assert (run.jam.P0, ch.seed, ch.width, ch.length, ch.n_granules, run.impact.dt_safety) == (1e5, 0, 1.0, 2.0, 500, 0.0)
    assert [type(v) for v in (run.jam.P0, ch.seed, ch.width, ch.n_granules, run.impact.free_rotations)] == [
        float, int, float, int, bool]
    assert "seed=0~N=500~W=1m~L=2m" in run.key


def test_impact_options_are_validated():
    with pytest.raises(ValueError, match="dt_safety"):
        ImpactParams(u_p=1.0, dt_safety=1.5, step="yade")
    with pytest.raises(ValueError, match="step must be one of arrays, yade, got 'lammps'"):
        ImpactParams(u_p=1.0, step="lammps")
    for needs_yade in (dict(dt_safety=0.5), dict(free_rotations=True)):  # the array step does neither
        with pytest.raises(ValueError, match='set step = "yade" for dt_safety or free_rotations'):
            ImpactParams(u_p=1.0, **needs_yade)
        assert ImpactParams(u_p=1.0, step="yade", **needs_yade).step == "yade"
    with pytest.raises(ValueError, match="record_interval"):
        ImpactParams(u_p=1.0, dt=1e-5, record_interval=1e-6)


def test_each_state_is_jammed_by_its_group_after_the_elastic_state_it_starts_from(tmp_path):
    """One YADE process per state jams it (when missing) and runs its impacts: the state is a target
    of its group's rule and of no other; a Brake group waits for the elastic state of its packing."""
    campaign = load("default")
    rules = [line for line in make_rules(campaign, tmp_path).splitlines() if " &: " in line]
    assert len(rules) == len(campaign.states) == 18
    state = "$(WORK)/states/P0$(E)50kPa~law$(E){}~seed$(E)1~N$(E)1375~W$(E)0.4m~L$(E)4m~jam$(E)hydrostatic/manifest.json"
    (brake,) = [line for line in rules if state.format("brake") in line.split(" &: ")[0].split()]
    (elastic,) = [line for line in rules if state.format("hertz") in line.split(" &: ")[0].split()]
    assert state.format("hertz") in brake.split(" &: ")[1].split()
    assert not any("manifest.json" in p for p in elastic.split(" &: ")[1].split())
    runs = [mk_name(f"$(WORK)/runs/{run.key}/summary.json") for run in campaign.groups[
        "P0=50kPa~law=brake~seed=1~N=1375~W=0.4m~L=4m~jam=hydrostatic"]]
    assert sorted(brake.split(" &: ")[0].split()) == sorted(runs + [state.format("brake")])


def mk_name(path: str) -> str:
    return path.replace("=", "$(E)")


def test_every_run_and_state_is_precious_to_make(tmp_path):
    """.DELETE_ON_ERROR deletes what a failed recipe touched, and a grouped rule's targets are
    all its recipe's: finished runs of a failing group were kept only because they had been phony."""
    campaign = load("default")
    lines = make_rules(campaign, tmp_path).splitlines()
    (precious,) = [line.split()[1:] for line in lines if line.startswith(".PRECIOUS:")]
    runs = [mk_name(f"$(WORK)/runs/{run.key}/summary.json") for run in campaign.runs]
    states = [mk_name(f"$(WORK)/states/{key}/manifest.json") for key in campaign.states]
    assert precious == runs + states and len(precious) == 54 + 18
    # the files the rules make are exactly those
    made = [t for line in lines if ":" in line and not line.startswith(("\t", "#", ".", "E :=", "CAMPAIGN_RUNS"))
            for t in line.split(" &: ")[0].split(":")[0].split()]
    assert sorted(made) == sorted(precious)


@pytest.mark.parametrize("precious", [True, False])
def test_a_failing_group_keeps_the_runs_it_finished(tmp_path, precious):
    """make with .DELETE_ON_ERROR, as the top Makefile: a group's recipe touches a finished run's
    summary, then fails. The summary is kept; without the .PRECIOUS line make deletes it."""
    spec = tmp_path / "two.toml"
    spec.write_text(campaign_text(u_p="[5.0, 20.0]"))
    campaign = load(spec)
    finished, unfinished = campaign.runs
    summary = fake_run(tmp_path / "runs", finished) / "summary.json"
    state = tmp_path / "states" / finished.state_key / "manifest.json"
    state.parent.mkdir(parents=True)
    state.write_text("{}")  # the state exists: only the group's rule runs
    rules = make_rules(campaign, tmp_path / "build", tmp_path / "runs")
    assert mk_name(f"$(WORK)/runs/{finished.key}/summary.json") not in rules.split(".PHONY:")[1].splitlines()[0]
    if not precious:
        rules = "\n".join(line for line in rules.splitlines() if not line.startswith(".PRECIOUS:"))
    (tmp_path / "rules.mk").write_text(rules)
    (tmp_path / "Makefile").write_text(".DELETE_ON_ERROR:\ninclude rules.mk\nall: $(CAMPAIGN_RUNS)\n")
    yade = tmp_path / "yade"  # a group that finishes one run (touches its summary) and fails
    yade.write_text(f"#!/bin/sh\ntouch '{summary}'\nexit 1\n")
    yade.chmod(0o755)
    proc = subprocess.run(["make", "--no-print-directory", "all", f"WORK={tmp_path}", f"YADE={yade}",
                           f"PYTHON={sys.executable}", "JOBS=1"], cwd=tmp_path, capture_output=True, text=True,
                          env={**os.environ, "MAKEFLAGS": ""}, timeout=60)
    assert proc.returncode != 0 and "FAILED  " in proc.stdout
    assert summary.exists() == precious
    assert ("Deleting file" in proc.stderr) != precious


def test_batch_table_lists_every_run_with_quoted_strings():
    text = batch_table(load("smoke"))
    header, *rows = text.strip().splitlines()
    names = header.split()
    assert names[0] == "description" and {"P0", "u_p", "law", "dt", "seed"} <= set(names)
    assert len(rows) == 4
    values = dict(zip(names, rows[0].split()))
    assert values["law"] == "'brake'" and float(values["P0"]) == 100e3  # readParamsFromTable eval()s them
    assert values["free_rotations"] == "False"  # a bare boolean, not the (true) string 'False'


def fake_run(runs_dir, run, wall=10.0, request=None):
    """A finished run directory as run.py leaves it, recording `request` (the run's own by default)."""
    directory = runs_dir / run.key
    directory.mkdir(parents=True)
    (directory / "params.json").write_text(json.dumps({"request": request or run.request()}))
    (directory / "summary.json").write_text(json.dumps({"status": "ok", "wall_time_s": wall}))
    return directory


def test_a_run_is_done_only_when_its_recorded_request_is_the_campaigns(tmp_path):
    """make and progress judged a run done by file times alone: a run made by hand with other
    options or by other code in the same directory was taken as the campaign's."""
    campaign = load("smoke")
    runs = tmp_path / "runs"
    done, other = campaign.runs[:2]  # seed 3's two runs; seed 4's two are not started
    fake_run(runs, done)
    fake_run(runs, other, request={**other.request(), "code": "0123456789abcdef"})
    phony = next(line for line in make_rules(campaign, tmp_path / "build", runs).splitlines()
                 if line.startswith(".PHONY:")).split()[1:]
    # every run not done is phony (make asks run.py, which judges the request): `other` among them
    assert phony == [f"$(WORK)/runs/{run.key}/summary.json".replace("=", "$(E)")
                     for run in campaign.runs if run is not done]
    pr = progress(campaign, runs, jobs=3, states_dir=tmp_path / "states")
    assert (pr["done"], pr["left"], pr["states_left"], pr["jobs"], pr["running"]) == (1, 3, 2, 3, [])
    assert pr["eta_s"] == pytest.approx((3 * 10.0 + 2 * STATE_COST_GUESS) / 3)  # the states to jam count
    with open(runs / other.key / ".lock", "w") as lock:  # run.py holds it while it works
        fcntl.flock(lock, fcntl.LOCK_EX)
        pr = progress(campaign, runs, jobs=3, states_dir=tmp_path / "states")
    assert pr["running"] == [other.key]
    assert f"running {other.key}" in progress_line(campaign, pr) and "on 3 jobs" in progress_line(campaign, pr)


def test_progress_from_the_command_line(tmp_path):
    campaign = load("smoke")
    fake_run(tmp_path / "runs", campaign.runs[0], wall=30.0)
    proc = subprocess.run([sys.executable, "-m", "campaigns.grid", "progress", "smoke", "--line", "--jobs", "2"],
                          cwd=ROOT, capture_output=True, text=True, env={**os.environ, "SHOCK_WORKDIR": str(tmp_path)})
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("campaign smoke: 1/4 runs done, 0 running, 3 left, 2 states to jam; "
                                  f"about {(3 * 30 + 2 * STATE_COST_GUESS) / 2 / 60:.1f} min to go on 2 jobs")


def test_the_runs_measured_over_two_processes_give_the_table_of_one(smoke, tmp_path):
    """make campaign JOBS=1 measured the runs in one process; two give the same files to the byte."""
    from postprocess.campaign.summary import summarise
    work, _ = smoke
    summarise(load("smoke"), work / "runs", work / "states", tmp_path, jobs=2)
    for name in ("summary.csv", "ensemble.csv"):
        assert (tmp_path / name).read_text() == (work / "results" / "smoke" / name).read_text()


def test_two_packing_ensemble_gives_summary_ensemble_figures_and_report(smoke):
    work, proc = smoke
    results = work / "results" / "smoke"
    table = pd.read_csv(results / "summary.csv")
    assert len(table) == 4 and set(table.u_p) == {5.0, 20.0} and set(table.seed) == {3, 4}
    assert (table.status == "ok").all()
    assert (table.v_s > 50).all() and (table.v_s_err < 0.1 * table.v_s).all()
    assert ((table.dEp_over_W > 0) & (table.dEp_over_W < 1)).all()
    for _, pair in table.groupby("seed"):  # stronger piston, more pressure, in each packing
        assert pair.sort_values("u_p").dynamic_pressure.is_monotonic_increasing
    assert (table.c_max > table.c_sound).all()
    # the ensemble: one row per u_p, the two packings' mean, spread and n, from the per-run rows
    ens = pd.read_csv(results / "ensemble.csv").sort_values("u_p")
    assert list(ens.u_p) == [5.0, 20.0] and (ens.n_usable == 2).all() and (ens.n_asked == 2).all()
    assert not ens.incomplete.any()
    for (_, point), (_, members) in zip(ens.iterrows(), table.sort_values("u_p").groupby("u_p")):
        for q in ("v_s", "dEp_over_W", "dynamic_pressure", "P0"):
            assert point[f"{q}_mean"] == pytest.approx(members[q].mean(), rel=1e-12)
            assert point[f"{q}_std"] == pytest.approx(members[q].std(ddof=1), rel=1e-9)
            assert point[f"{q}_sem"] == pytest.approx(members[q].std(ddof=1) / 2**0.5, rel=1e-9)
            assert point[f"{q}_n"] == 2
        # two packings are two different states: their front speeds differ, their spread is real
        assert 0 < point["v_s_std"] < 0.1 * point["v_s_mean"]
    figures = sorted(p.name for p in results.glob("fig*.png"))
    assert len(figures) == 11 and all((results / f).stat().st_size > 10_000 for f in figures)
    report = (results / "report.md").read_text()
    assert "fig07_speed_elastoplastic.png" in report and "| brake |" in report
    assert "4/4 runs done" in proc.stdout


def test_campaign_resumes_only_what_is_unfinished(smoke):
    work, _ = smoke
    runs = sorted((work / "runs").glob("*/summary.json"))
    kept, removed = runs[:2]
    stamp = kept.stat().st_mtime
    state = json.loads((removed.parent / "params.json").read_text())["state_dir"]
    state_stamp = (Path(state) / "state.yade.gz").stat().st_mtime_ns
    removed.unlink()
    proc = subprocess.run(["make", "--no-print-directory", "campaign", "CAMPAIGN=smoke", f"WORK={work}"],
                          cwd=ROOT, capture_output=True, text=True, timeout=3600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert removed.exists() and kept.stat().st_mtime == stamp
    assert (Path(state) / "state.yade.gz").stat().st_mtime_ns == state_stamp  # the state was reused
    assert json.loads(removed.read_text())["status"] == "ok"


def test_a_failing_run_keeps_its_output_and_names_its_log(tmp_path):
    """A failing run's output went to /dev/null and the message pointed to a log that may not exist."""
    spec = tmp_path / "failing.toml"
    spec.write_text('P0 = [100e3]\nu_p = [5.0]\nlaw = ["brake"]\nseed = [3]\ndt = [2e-4, 3e-4]\nrecord_interval = 3e-4\n'
                    '[channel]\nwidth = 0.4\nlength = 0.8\nn_granules = 275\n')
    env = {**os.environ, "MAKEFLAGS": "", "SHOCK_WORKDIR": str(tmp_path)}
    subprocess.run([sys.executable, "-m", "campaigns.grid", "make", str(spec)], cwd=ROOT, env=env, check=True,
                   capture_output=True)
    proc = subprocess.run(["make", "--no-print-directory", "-f", "Makefile", "-f",
                           str(tmp_path / "build" / "campaigns" / "failing.mk"), "campaign-runs",
                           "CAMPAIGN=failing", f"WORK={tmp_path}", "JOBS=1"],
                          cwd=ROOT, capture_output=True, text=True, env=env, timeout=1800)
    assert proc.returncode != 0
    (line,) = [l for l in proc.stdout.splitlines() if l.startswith("FAILED")]
    log = Path(line.split("log: ")[1].rstrip(")"))
    assert "(exit 1;" in line and log.exists()
    text = log.read_text()
    assert "unstable time step" in text  # the run's own message, kept
    # both impacts of the state were tried, each with its own step, each named with its message
    assert [l.split("(")[1].split(")")[0] for l in text.splitlines() if l.startswith("run: bad input (")] == [
        r.key for r in load(spec).runs]


def test_an_impact_made_second_in_its_process_is_the_impact_made_alone(smoke, tmp_path):
    """A process makes every impact of a state in turn: the second must not inherit anything of
    the first (engines, the law's history, the recorder), so alone it gives the same numbers to the bit."""
    work, _ = smoke
    second = load("smoke").groups
    run = next(iter(second.values()))[1]
    proc = subprocess.run([str(ROOT / "bin" / "yade"), "-n", "-j1", "-x", "yade_scripts/run.py", *run.args(),
                           "--states", str(work / "states"), "--runs", str(tmp_path)],
                          cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert "run: reusing" not in proc.stdout  # made again, from the same state
    grouped, alone = np.load(work / "runs" / run.key / "series.npz"), np.load(tmp_path / run.key / "series.npz")
    assert grouped.files == alone.files and len(alone["t"]) > 10
    differ = [k for k in alone.files if not np.array_equal(grouped[k], alone[k])]
    assert differ == []
    timing = {"wall_time_s", "steps_per_s", "recorder_share", "save_s"}
    a, b = (json.loads((d / run.key / "summary.json").read_text()) for d in (work / "runs", tmp_path))
    assert {k: v for k, v in a.items() if k not in timing} == {k: v for k, v in b.items() if k not in timing}
