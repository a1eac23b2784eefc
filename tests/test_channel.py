"""One run of the study on a small channel (0.4 m x 0.8 m, 275 granules), through yade_scripts/run.py:
jamming, the impact, its energy balance, the stop rule, the blow-up detector, cached states, bad input."""

import json
import shutil
import subprocess

import numpy as np
import pytest

from conftest import ROOT, YADE

SMALL = ["--n_granules", "275", "--length", "0.8", "--width", "0.4", "--seed", "3"]
P0 = 100e3


def run(args, tmp, check=True, threads=1):
    cmd = [str(YADE), "-n", "-j", str(threads), "-x", "yade_scripts/run.py", *SMALL,
           "--states", str(tmp / "states"), "--runs", str(tmp / "runs"), *map(str, args)]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=1800)
    if check and proc.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} exited {proc.returncode}\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    return proc


def summary_of(proc):
    line = [l for l in proc.stdout.splitlines() if l.startswith("summary: ")][-1]
    return json.loads(line[len("summary: "):])


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    if not YADE.exists():
        pytest.fail("bin/yade is missing: run `make setup`")
    return tmp_path_factory.mktemp("channel")


@pytest.fixture(scope="module")
def impacts(workdir):
    """A Hertz and a Brake impact at 10 m/s from states jammed at 100 kPa."""
    out = {}
    for law in ("hertz", "brake"):
        proc = run(["--law", law, "--P0", P0, "--u_p", 10, "--dt", 1e-7, "--record_interval", 2e-5,
                    "--far_zone", 0.1], workdir)
        s = summary_of(proc)
        run_dir = workdir / "runs" / s["key"]
        state_key = s["key"].split("~u_p=")[0]
        out[law] = {"summary": s, "series": dict(np.load(run_dir / "series.npz")),
                    "manifest": json.loads((workdir / "states" / state_key / "manifest.json").read_text()),
                    "dir": run_dir}
    return out


@pytest.mark.parametrize("law", ["hertz", "brake"])
def test_jammed_state_carries_P0_at_rest_near_hydrostatic(impacts, law):
    report = impacts[law]["manifest"]["report"]
    final = report["brake" if law == "brake" else "elastic"]
    assert report["elastic"]["P0"] == pytest.approx(P0, rel=0.02)
    assert final["P0"] == pytest.approx(P0, rel=0.03)
    if law == "brake":  # yielded contacts relax a little under the fixed walls after the switch
        assert -0.001 < report["brake"]["P0_drop_at_switch"] < 0.03
    assert final["KE"] <= 1e-8
    assert 0.85 < final["stress_ratio"] < 1.15
    assert 3.0 < final["coordination"] < 4.5  # frictionless discs jam near isostaticity (4)
    if law == "brake":
        # at 100 kPa a typical contact carries ~P0 D^2 = 160 N against F_y = 32-129 N between
        # granules: many, but not all, contacts are past yield before the switch, and stay so
        over = report["elastic"]["over_yield_fraction"]
        assert 0.05 < over < 0.95
        assert final["yielded_fraction"] >= 0.9 * over


@pytest.mark.parametrize("law", ["hertz", "brake"])
def test_piston_work_is_kinetic_plus_elastic_plus_plastic(impacts, law):
    s = impacts[law]["series"]
    W = s["W"]
    stored = (s["KE"] - s["KE"][0]) + (s["U"] - s["U"][0]) + s["E_p"]
    late = W > 0.2 * W[-1]
    assert np.all(np.abs(W[late] - stored[late]) <= 0.01 * W[late])
    if law == "hertz":
        assert np.all(s["E_p"] == 0)
    else:
        assert s["E_p"][-1] > 0.01 * W[-1]  # plastic dissipation matters at 10 m/s


@pytest.mark.parametrize("law", ["hertz", "brake"])
def test_front_moves_away_from_the_piston_and_the_run_stops_before_reflection(impacts, law):
    run_ = impacts[law]
    s, summary = run_["series"], run_["summary"]
    assert summary["status"] == "ok" and summary["stop_reason"].startswith("front reached")
    front = []
    for x, vx in zip(s["x"], s["vx"]):
        moving = vx > 0.005
        front.append(x[moving].max() if moving.any() else np.nan)
    front = np.array(front)[1:]
    assert np.all(np.diff(front[np.isfinite(front)]) >= -0.05)  # advances (bin noise aside)
    assert front[-1] - front[np.isfinite(front)][0] > 0.3
    # nothing has come back: granules near the far wall still at rest when the run stopped
    far = s["x"][-1] > float(s["x_right"]) - 0.05
    assert np.all(np.abs(s["vx"][-1][far]) < 0.005)
    assert summary["max_overlap_ratio"] < 1
    assert s["n_new"][0] == 0 and s["n_new"][-1] > 0  # contacts made by the shock, counted by the probe
    for name in ("params.json", "series.npz", "log.txt", "summary.json"):
        assert (run_["dir"] / name).exists()
    params = json.loads((run_["dir"] / "params.json").read_text())
    assert params["versions"]["yade"] == "2025.2.0" and params["versions"]["git"]


def test_cached_state_gives_the_same_impact_as_a_fresh_jam(impacts, workdir, tmp_path):
    """With one thread YADE is deterministic: a fresh jam with the same seed and the cached
    state give bitwise equal series."""
    fresh = tmp_path / "fresh"
    proc = run(["--law", "brake", "--P0", P0, "--u_p", 10, "--dt", 1e-7, "--record_interval", 2e-5,
                "--far_zone", 0.1], fresh)
    s = summary_of(proc)
    again = dict(np.load(fresh / "runs" / s["key"] / "series.npz"))
    ref = impacts["brake"]["series"]
    for name in ("x", "vx", "F_piston", "W", "E_p"):
        assert np.array_equal(again[name], ref[name]), name
    assert "reusing" not in proc.stdout
    proc = run(["--law", "brake", "--P0", P0, "--u_p", 10, "--dt", 1e-7, "--record_interval", 2e-5,
                "--far_zone", 0.1], fresh)
    assert "reusing" in proc.stdout
    assert np.array_equal(dict(np.load(fresh / "runs" / s["key"] / "series.npz"))["x"], ref["x"])


def test_corrupt_or_stale_state_is_rebuilt(impacts, workdir, tmp_path):
    key = impacts["brake"]["summary"]["key"].split("~u_p=")[0]
    states = tmp_path / "states"
    shutil.copytree(workdir / "states" / key, states / key)
    state = states / key / "state.yade.gz"
    state.write_bytes(state.read_bytes()[:1000])  # truncated
    proc = run(["--law", "brake", "--P0", P0, "--jam_only"], tmp_path)
    assert "rebuilding" in proc.stdout
    manifest = json.loads((states / key / "manifest.json").read_text())
    assert manifest["report"]["P0"] == pytest.approx(P0, rel=0.02)


def test_a_step_past_the_critical_one_is_stopped_and_gives_no_numbers(impacts, workdir):
    from postprocess.analysis import analyse
    assert impacts["brake"]["summary"]["status"] == "ok"
    assert impacts["brake"]["summary"]["dt_ratio_max"] < 0.05  # 1e-7 s is far inside the stable range
    # below the critical step of the jammed state (so not refused), far above that of the shock
    proc = run(["--law", "brake", "--P0", P0, "--u_p", 70, "--dt", 2e-5, "--record_interval", 2e-5,
                "--far_zone", 0.1], workdir, check=False)
    assert proc.returncode == 2, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert "run: stopped early:" in proc.stderr and "lower dt" in proc.stderr
    (directory,) = (workdir / "runs").glob("*u_p=70mps~dt=2e-05~rec=2e-05")
    summary = json.loads((directory / "summary.json").read_text())
    assert summary["status"] in ("unstable", "blown-up")
    row = analyse(directory)  # no front speed, dissipation or pressure from such a run
    assert row["status"] == summary["status"] and "v_s" not in row and "dEp_over_W" not in row


def test_adaptive_step_runs_far_above_1e_7_with_the_same_front(impacts, workdir):
    proc = run(["--law", "brake", "--P0", P0, "--u_p", 10, "--dt_safety", 0.5, "--record_interval", 2e-5,
                "--far_zone", 0.1], workdir)
    s = summary_of(proc)
    assert s["status"] == "ok" and s["dt_ratio_max"] < 1
    assert s["dt_mean"] > 2e-6  # the stepper grows dt from 1e-7 to near the contacts' limit
    assert abs(s["balance_error"]) < 0.01
    assert s["E_p"] == pytest.approx(impacts["brake"]["summary"]["E_p"], rel=0.03)


@pytest.mark.parametrize("args, message", [
    (["--P0", -5], "P0 must be"), (["--P0", 0], "P0 must be"), (["--u_p", 0], "u_p must be"),
    (["--u_p", 200], "u_p must be"), (["--width", 0.05], "too small"), (["--law", "foo"], "unknown law"),
    (["--dt", 2e-4, "--record_interval", 2e-4], "unstable time step")])
def test_bad_input_is_refused_with_a_clear_error(impacts, workdir, tmp_path, args, message):
    states = workdir if args[0] == "--dt" else tmp_path  # --dt needs the cached state to judge
    proc = run(["--law", "brake", "--P0", P0, *args], states, check=False)
    assert proc.returncode == 1
    assert message in proc.stderr
    if states is tmp_path:
        assert not (tmp_path / "states").exists()  # refused before any work


def test_yade_batch_runs_a_table_line(tmp_path):
    """The same script through yade-batch and a parameter table (what campaigns emit)."""
    table = tmp_path / "table.txt"
    table.write_text("description P0 u_p law n_granules length width seed record_interval far_zone\n"
                     "small 100e3 10.0 'brake' 275 0.8 0.4 3 2e-5 0.1\n")
    proc = subprocess.run([str(ROOT / "bin" / "yade-batch"), "--job-threads=1", "--log", str(tmp_path / "@.log"),
                           str(table), str(ROOT / "yade_scripts" / "run.py")],
                          cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    (summary,) = (tmp_path / "runs").glob("*/summary.json")
    s = json.loads(summary.read_text())
    assert s["status"] == "ok" and s["u_p"] == 10.0 and s["P0"] == pytest.approx(100e3, rel=0.02)
