"""The SLURM submission (campaigns/slurm.py): what it plans from what is done, its sbatch commands,
and the smoke campaign on a live one-node SLURM on this machine (setup/slurm_local.sh), whose
summary must equal the local `make campaign`'s."""

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from campaigns import slurm, slurm_mpi
from crosscheck import lammps_run
from campaigns.grid import load
from conftest import ROOT
from protocol.params import ImpactParams, JamParams
from protocol.store import STATE_SOURCES, file_sha256, material_record, sources_hash

SMALL_CHANNEL = "[channel]\nwidth = 0.4\nlength = 0.8\nn_granules = 275\n"
#: Job states SLURM leaves a job in once it has ended (scontrol's view; no accounting here).
ENDED = {"COMPLETED", "FAILED", "CANCELLED", "TIMEOUT", "OUT_OF_MEMORY", "NODE_FAIL", "PREEMPTED", "BOOT_FAIL",
         "DEADLINE"}


def campaign_file(directory: Path, name: str, seeds=(3,), laws=("brake",)) -> Path:
    """A smoke-like campaign (the smoke campaign's runs for seed 3 and law brake)."""
    path = directory / f"{name}.toml"
    path.write_text(f"P0 = [100e3]\nu_p = [5.0, 20.0]\nlaw = {list(laws)!r}\nseed = {list(seeds)!r}\n".replace("'", '"')
                    + "dt = 1e-7\nrecord_interval = 2e-5\nfar_zone = 0.1\n" + SMALL_CHANNEL)
    return path


def fake_state(states: Path, jam: JamParams):
    """A state directory that params.state_is_done accepts."""
    directory = states / jam.key
    directory.mkdir(parents=True)
    (directory / "state.yade.gz").write_bytes(b"state")
    (directory / "manifest.json").write_text(json.dumps(
        {"params": jam.as_dict(), "material": material_record(jam.material), "code": sources_hash(STATE_SOURCES),
         "sha256": file_sha256(directory / "state.yade.gz")}))


def fake_run(runs: Path, run):
    directory = runs / run.key
    directory.mkdir(parents=True)
    (directory / "params.json").write_text(json.dumps({"request": run.request()}))
    (directory / "summary.json").write_text(json.dumps({"status": "ok"}))


def test_the_plan_skips_what_is_done_and_jams_a_brake_state_after_its_elastic_one(tmp_path):
    campaign = load(campaign_file(tmp_path, "two", seeds=(3, 4), laws=("hertz", "brake")))
    work = tmp_path / "work"
    p = slurm.plan(campaign, work)
    assert (p.elastic, p.brake_after_elastic, p.brake, p.runs_done) == ([0, 1], [0, 1], [], 0)
    assert sorted(len(r) for r in p.runs.values()) == [2, 2, 2, 2]
    # packing 0 (seed 3): its elastic state and its Hertz runs done; its Brake state alone is left
    seed3 = [r for r in campaign.runs if r.jam.channel.seed == 3]
    fake_state(work / "states", slurm.packing_of(seed3[0].jam))
    for run in seed3:
        if run.jam.law == "hertz":
            fake_run(work / "runs", run)
    p = slurm.plan(campaign, work)
    assert (p.elastic, p.brake_after_elastic, p.brake, p.runs_done) == ([1], [1], [0], 2)
    assert all(campaign.runs[i].jam.law == "brake" or campaign.runs[i].jam.channel.seed == 4
               for runs in p.runs.values() for i in runs)
    for run in campaign.runs:
        if not (work / "runs" / run.key).exists():
            fake_run(work / "runs", run)
    p = slurm.plan(campaign, work)
    assert (p.elastic, p.brake_after_elastic, p.brake, p.runs, p.runs_done) == ([], [], [], {}, 8)


def test_array_lists_are_compact():
    assert slurm.array_spec([7, 0, 1, 2, 3, 9, 10]) == "0-3,7,9-10" and slurm.array_spec([4]) == "4"


def test_job_ids_are_read_with_or_without_a_cluster_name():
    assert slurm.parse_job_id("1234\n") == "1234" and slurm.parse_job_id("1234;cluster2\n") == "1234"
    with pytest.raises(slurm.SubmitError):
        slurm.parse_job_id("sbatch: error: Batch job submission failed\n")


def test_submission_commands_and_absolute_scripts(tmp_path):
    """Against a stand-in sbatch that answers `id;cluster`: each job's dependencies as planned, every
    path in the scripts absolute; refused while the last submission is queued, or when the campaign
    changed since `make slurm`."""
    spec = campaign_file(tmp_path, "two", seeds=(3,), laws=("hertz", "brake"))
    campaign, work, directory = load(spec), tmp_path / "work", tmp_path / "work" / "build" / "slurm" / "two"
    slurm.write(campaign, directory, work, dict(campaign=str(spec), partition="short", account=None, time=None, mem="3G"))
    jam = (directory / "jam.sh").read_text()
    assert "#SBATCH --partition=short" in jam and "#SBATCH --mem=3G" in jam and "--account" not in jam
    assert f"#SBATCH --time={slurm.DEFAULT_TIME['jam']}" in jam and f"--states {work}/states" in jam
    assert f"exec {ROOT}/bin/yade -n -j1 -x {ROOT}/yade_scripts/run.py --jam_only" in jam
    assert f"--runs {work}/runs" in (directory / "run.sh").read_text()
    assert f"export SHOCK_WORKDIR={work}" in (directory / "post.sh").read_text()
    fake = tmp_path / "sbatch"
    fake.write_text(f'#!/bin/bash\necho "$*" >> {tmp_path}/calls\nn=$(wc -l < {tmp_path}/calls)\necho "$((100 + n));c2"\n')
    fake.chmod(0o755)
    result = slurm.submit(campaign, directory, work, sbatch=str(fake), log=lambda _: None)
    calls = (tmp_path / "calls").read_text().splitlines()
    assert [j["id"] for j in result["jobs"]] == ["101", "102", "103", "104", "105"]
    assert calls[0] == f"--parsable --array=0 {directory}/jam.sh hertz"
    assert calls[1] == f"--parsable --array=0 --dependency=aftercorr:101 --kill-on-invalid-dep=yes {directory}/jam.sh brake"
    after = {("hertz" if "law=hertz" in j["what"] else "brake"): j["after"] for j in result["jobs"][2:4]}
    assert after == {"hertz": "afterok:101_0", "brake": "afterok:102_0"}  # each state's own task
    assert calls[4] == f"--parsable --dependency=afterany:101:102:103:104 {directory}/post.sh"
    assert json.loads((directory / "submitted.json").read_text())["jobs"] == result["jobs"]
    queued = tmp_path / "squeue"  # the jobs just submitted, still in the queue
    queued.write_text('#!/bin/bash\necho "103_[0-1]"; echo 105\n')
    queued.chmod(0o755)
    with pytest.raises(slurm.SubmitError, match="jobs 103, 105 of the last submission are still pending"):
        slurm.submit(campaign, directory, work, sbatch=str(fake), squeue=str(queued))
    with pytest.raises(slurm.SubmitError, match="rerun `make slurm`"):
        slurm.submit(load(campaign_file(tmp_path, "two", seeds=(4,))), directory, work, sbatch=str(fake))


# ---------------------------------------------------------------- the live cluster

@pytest.fixture(scope="module")
def cluster():
    """A one-node SLURM on localhost for this module; its environment for the clients."""
    if os.geteuid() != 0:
        pytest.skip("the live SLURM test needs root (slurmd runs jobs as their users; munged as munge)")
    missing = [p for p in ("munged", "slurmctld", "slurmd", "sbatch", "squeue", "scontrol")
               if not (shutil.which(p) or Path("/usr/sbin", p).exists())]
    if missing:
        pytest.skip(f"SLURM is not installed ({', '.join(missing)} missing): `make setup` installs slurm-wlm and munge")
    directory = Path(tempfile.mkdtemp(prefix="brake-shock-slurm-", dir="/tmp"))
    script = ROOT / "setup" / "slurm_local.sh"
    t0 = time.time()
    proc = subprocess.run([str(script), "start", str(directory)], capture_output=True, text=True, timeout=60)
    if proc.returncode == 3:
        shutil.rmtree(directory)
        pytest.skip(f"cannot start a local SLURM: {proc.stderr.strip()}")
    try:
        assert proc.returncode == 0, proc.stdout + proc.stderr
        print(f"local SLURM up in {time.time() - t0:.1f} s")
        yield {**os.environ, "SLURM_CONF": str(directory / "slurm.conf"), "MAKEFLAGS": ""}
    finally:
        subprocess.run([str(script), "stop", str(directory)], capture_output=True, text=True, timeout=60)
        shutil.rmtree(directory, ignore_errors=True)


def job_states(env, job_ids) -> dict[str, str]:
    """'ID' or 'ID_TASK' -> JobState, from scontrol (finished jobs stay in its view for MinJobAge)."""
    out = {}
    for job_id in job_ids:
        text = subprocess.run(["scontrol", "-o", "show", "job", job_id], env=env, capture_output=True,
                              text=True, check=True).stdout
        for line in text.splitlines():
            fields = dict(f.split("=", 1) for f in line.split() if "=" in f)
            tasks = task_ids(fields["ArrayTaskId"]) if "ArrayTaskId" in fields else [None]
            out.update({f"{job_id}_{t}" if t is not None else job_id: fields["JobState"] for t in tasks})
    return out


def task_ids(spec: str) -> list[int]:
    """The tasks of scontrol's ArrayTaskId: one, or a list of ranges for tasks that never started."""
    out = []
    for part in spec.split("%")[0].split(","):
        first, _, last = part.partition("-")
        out += range(int(first), int(last or first) + 1)
    return out


def wait_for(env, jobs, timeout=900) -> dict[str, str]:
    """Wait until every job (arrays: every task) has ended; their states."""
    ids = [j["id"] for j in jobs]
    deadline = time.time() + timeout
    while True:
        states = job_states(env, ids)
        if all(s in ENDED for s in states.values()):
            return states
        if time.time() > deadline:
            raise AssertionError(f"jobs still not ended after {timeout} s: {states}")
        time.sleep(0.5)


def submit(env, submit_script: Path) -> list[dict]:
    proc = subprocess.run([str(submit_script)], env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return json.loads((submit_script.parent / "submitted.json").read_text())["jobs"]


@pytest.fixture(scope="module")
def slurm_smoke(cluster, tmp_path_factory):
    """`make slurm CAMPAIGN=smoke` into a fresh WORK, submitted and waited for."""
    work = tmp_path_factory.mktemp("slurm-work")
    proc = subprocess.run(["make", "--no-print-directory", "slurm", "CAMPAIGN=smoke", f"WORK={work}"],
                          cwd=ROOT, env=cluster, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    t0 = time.time()
    jobs = submit(cluster, work / "build" / "slurm" / "smoke" / "submit.sh")
    states = wait_for(cluster, jobs)
    print(f"smoke campaign on SLURM: {time.time() - t0:.1f} s from submission to the report")
    return work, jobs, states


def test_the_smoke_campaign_on_slurm_gives_the_local_campaigns_numbers(slurm_smoke, smoke):
    work, jobs, states = slurm_smoke
    assert [j["what"].split()[0] for j in jobs] == ["jam", "jam", "runs", "runs", "summary,"]
    assert jobs[1]["after"] == f"aftercorr:{jobs[0]['id']}"  # the Brake state after its elastic state
    assert set(states.values()) == {"COMPLETED"}, states
    local = pd.read_csv(smoke[0] / "results" / "smoke" / "summary.csv")
    remote = pd.read_csv(work / "results" / "smoke" / "summary.csv")
    assert len(remote) == 4 and list(remote.columns) == list(local.columns)
    # every number but the wall time, exactly: each run is deterministic on one thread
    pd.testing.assert_frame_equal(remote.drop(columns="wall_time_s"), local.drop(columns="wall_time_s"),
                                  check_exact=True)
    # and the same report and figures as make campaign's postprocessing
    def outputs(results):
        return sorted(p.name for p in results.iterdir() if p.name == "report.md" or p.name.startswith("fig"))
    assert outputs(work / "results" / "smoke") == outputs(smoke[0] / "results" / "smoke") != []


def test_a_resubmission_after_all_ran_submits_only_the_postprocessing(cluster, slurm_smoke):
    work, _, _ = slurm_smoke
    summary = work / "results" / "smoke" / "summary.csv"
    before = summary.stat().st_mtime_ns
    jobs = submit(cluster, work / "build" / "slurm" / "smoke" / "submit.sh")
    assert [(j["what"], j["after"]) for j in jobs] == [("summary, figures and report", None)]
    assert set(wait_for(cluster, jobs).values()) == {"COMPLETED"}
    assert summary.stat().st_mtime_ns > before  # written again, from the same runs


def test_a_failed_jam_cancels_its_own_runs_only(cluster, slurm_smoke, tmp_path):
    """Two packings: seed 3's states are copied from the smoke campaign (done), so its runs start at once;
    seed 4's elastic state is blocked by a file where its directory goes, so its jam fails: its
    Brake jam and its runs must be cancelled, not left pending, and seed 3's runs must finish."""
    spec = campaign_file(tmp_path, "broken", seeds=(3, 4))
    campaign = load(spec)
    work = tmp_path / "work"
    smoke_states = slurm_smoke[0] / "states"
    seed3 = [r.jam for r in campaign.runs if r.jam.channel.seed == 3]
    for key in {slurm.packing_of(jam).key for jam in seed3} | {jam.key for jam in seed3}:
        if (smoke_states / key).exists():
            shutil.copytree(smoke_states / key, work / "states" / key)
    broken = slurm.packing_of(next(r.jam for r in campaign.runs if r.jam.channel.seed == 4))
    (work / "states" / broken.key).write_text("not a state directory\n")
    env = {**cluster, "SHOCK_WORKDIR": str(work)}
    proc = subprocess.run([sys.executable, "-m", "campaigns.slurm", "write", str(spec)], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    jobs = submit(env, work / "build" / "slurm" / "broken" / "submit.sh")
    by_what = {j["what"]: j for j in jobs}
    states = wait_for(cluster, jobs)
    elastic = by_what["jam elastic states"]["id"]
    brake = by_what["jam Brake states after their elastic state"]["id"]
    seed3, seed4 = (by_what[f"runs of {key}"]["id"] for key in campaign.states)  # seeds 3 and 4, Brake
    assert states[f"{elastic}_1"] == "FAILED"  # packing 1 is seed 4
    assert states[f"{brake}_1"] == "CANCELLED"
    assert {states[f"{seed4}_{i}"] for i in (2, 3)} == {"CANCELLED"}
    assert {states[f"{seed3}_{i}"] for i in (0, 1)} == {"COMPLETED"}
    assert states[by_what["summary, figures and report"]["id"]] in {"COMPLETED", "FAILED"}  # it ran, after all
    for run in campaign.runs:
        done = (work / "runs" / run.key / "summary.json").exists()
        assert done == (run.jam.channel.seed == 3), run.key


# ---------------------------------------------------------------- one LAMMPS run over MPI ranks

def test_the_mpi_job_asks_for_its_ranks_and_nodes_and_launches_lammps_with_srun(tmp_path):
    text = slurm_mpi.job_script(tmp_path / "state", tmp_path / "run", u_p=10.0, t_end=1e-3, ranks=8, nodes=2, mpi="pmi2")
    assert "#SBATCH --ntasks=8" in text and "#SBATCH --nodes=2" in text
    assert "--launcher 'srun --mpi=pmi2 --ntasks=8 --nodes=2'" in text and "crosscheck.lammps_run" in text
    with pytest.raises(ValueError, match="ranks >= nodes"):
        slurm_mpi.job_script(tmp_path / "state", tmp_path / "run", u_p=10.0, t_end=1e-3, ranks=2, nodes=3)


def test_one_lammps_run_over_two_ranks_as_a_slurm_job_integrates_the_serial_run(cluster, tmp_path):
    """A small Brake state impacted in LAMMPS by a SLURM job over 2 MPI ranks (srun), against the
    same impact on one rank here: the ranks only reorder the sums of the forces."""
    subprocess.run([str(ROOT / "bin" / "yade"), "-n", "-j1", "-x", "yade_scripts/run.py", "--jam_only", "--law", "brake",
                    "--P0", "100e3", "--n_granules", "275", "--length", "0.8", "--seed", "3",
                    "--states", str(tmp_path / "states")], cwd=ROOT, check=True, capture_output=True)
    (state,) = (d for d in (tmp_path / "states").iterdir() if "law=brake" in d.name)
    t_end, impact = 3e-4, ImpactParams(u_p=20.0, record_interval=2e-5)
    out = tmp_path / "runs" / "mpi"
    script = slurm_mpi.write(out, slurm_mpi.job_script(state, out, impact.u_p, t_end, ranks=2,
                                                       record_interval=impact.record_interval))
    proc = subprocess.run(["sbatch", "--parsable", str(script)], env=cluster, capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 0, proc.stderr
    states = wait_for(cluster, [{"id": slurm.parse_job_id(proc.stdout)}])
    assert set(states.values()) == {"COMPLETED"}, (states, list((out.parent / "logs").glob("*")))
    assert "2 by 1 by 1 MPI processor grid" in (out / "lammps.log").read_text()
    assert json.loads((out / "summary.json").read_text())["launcher"].startswith("srun --mpi=pmix --ntasks=2")
    serial = tmp_path / "runs" / "serial"
    lammps_run.run(state, lammps_run.Impact.from_state(state, impact, t_end), serial, log=lambda _: None)
    a, b = (np.load(d / "series.npz") for d in (out, serial))
    assert np.array_equal(a["t"], b["t"]) and a["W"][-1] > 0 and a["E_p"][-1] > 0
    for name in ("W", "KE", "E_p", "U", "F_piston", "x"):
        assert np.allclose(a[name], b[name], rtol=1e-9, atol=1e-12 * np.abs(b[name]).max()), name
