"""One run of the study on a small channel (0.4 m x 0.8 m, 275 granules), through yade_scripts/run.py:
jamming, the impact, its energy balance, the stop rule, the blow-up detector, cached states, bad input."""

import importlib.metadata
import json
import os
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import DRIVERS, ROOT, YADE, run_yade
from protocol.params import Channel, JamParams
from protocol.study import FIRST_GRANULE
from protocol.rules import EXIT_CODES, rest_speed_limit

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
    assert final["KE"] <= JamParams.ke_max
    # each wall pair was jammed to P0 on its own (pressure control): YADE measures it at rest
    assert report["minimisation"]["method"] == "hydrostatic"
    assert report["elastic"]["sigma_xx"] == pytest.approx(P0, rel=0.005)
    assert report["elastic"]["sigma_yy"] == pytest.approx(P0, rel=0.005)
    assert 0.98 < final["stress_ratio"] < 1.02  # the switch to Brake keeps it hydrostatic too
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
    assert summary["status"] == "ok" and summary["stop_reason"].startswith("front (")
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


def test_the_path_through_jamming_is_kept_and_a_damaged_one_made_again(impacts, workdir, tmp_path):
    """Both laws' states of one fill went through jamming once; a state jammed from the kept path is
    the state jammed without it, and a damaged path is made again, to the same state."""
    kept = list((workdir / "states" / "through").glob("*.npz"))
    assert [p.name.split("~seed")[0] for p in kept] == ["P0=25kPa~law=hertz"]
    shutil.copytree(workdir / "states" / "through", tmp_path / "states" / "through")
    key = impacts["hertz"]["summary"]["key"].split("~u_p=")[0]
    reference = np.load(workdir / "states" / key / "network.npz")

    def jam_again(expected):
        shutil.rmtree(tmp_path / "states" / key, ignore_errors=True)
        proc = run(["--law", "hertz", "--P0", P0, "--jam_only"], tmp_path)
        assert expected in proc.stdout
        state = np.load(tmp_path / "states" / key / "network.npz")
        assert np.array_equal(state["x"], reference["x"]) and np.array_equal(state["y"], reference["y"])
    jam_again("the path through jamming from")
    (tmp_path / "states" / "through" / kept[0].name).write_bytes(b"not an npz")
    jam_again("cannot be read")


def test_a_step_past_the_critical_one_is_stopped_and_gives_no_numbers(impacts, workdir):
    from postprocess.run.measures import analyse
    assert impacts["brake"]["summary"]["status"] == "ok"
    assert impacts["brake"]["summary"]["dt_ratio_max"] < 0.05  # 1e-7 s is far inside the stable range
    # below the critical step of the jammed state (so not refused), far above that of the shock
    proc = run(["--law", "brake", "--P0", P0, "--u_p", 70, "--dt", 2e-5, "--record_interval", 2e-5,
                "--far_zone", 0.1], workdir, check=False)
    (directory,) = (workdir / "runs").glob("*u_p=70mps~dt=2e-05~rec=2e-05*")
    summary = json.loads((directory / "summary.json").read_text())
    assert summary["status"] in ("unstable", "blown-up")
    assert proc.returncode == EXIT_CODES[summary["status"]] != 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert "run: stopped early" in proc.stderr and "lower dt" in proc.stderr
    row = analyse(directory)  # no front speed, dissipation or pressure from such a run
    assert row["status"] == summary["status"] and "v_s" not in row and "dEp_over_W" not in row


def test_adaptive_step_runs_far_above_1e_7_with_the_same_front(impacts, workdir):
    proc = run(["--law", "brake", "--P0", P0, "--u_p", 10, "--dt_safety", 0.5, "--step", "yade", "--record_interval", 2e-5,
                "--far_zone", 0.1], workdir)
    s = summary_of(proc)
    assert s["status"] == "ok" and s["dt_ratio_max"] < 1
    assert s["dt_mean"] > 2e-6  # the stepper grows dt from 1e-7 to near the contacts' limit
    assert abs(s["balance_error"]) < 0.01
    assert s["E_p"] == pytest.approx(impacts["brake"]["summary"]["E_p"], rel=0.03)


@pytest.mark.parametrize("args, message", [
    (["--P0", -5], "P0 must be"), (["--P0", 0], "P0 must be"), (["--u_p", 0], "u_p must be"),
    (["--u_p", 200], "u_p must be"), (["--width", 0.05], "too small"), (["--law", "foo"], "unknown law"),
    (["--material", "steel"], "unknown material 'steel': no file contact_law/materials/steel.json"),
    (["--dt", 2e-4, "--record_interval", 2e-4], "unstable time step")])
def test_bad_input_is_refused_with_a_clear_error(impacts, workdir, tmp_path, args, message):
    states = workdir if args[0] == "--dt" else tmp_path  # --dt needs the cached state to judge
    proc = run(["--law", "brake", "--P0", P0, *args], states, check=False)
    assert proc.returncode == 1
    assert message in proc.stderr
    if states is tmp_path:
        assert not (tmp_path / "states").exists()  # refused before any work


def test_a_state_not_at_rest_for_the_piston_is_refused(impacts, workdir):
    """A state's own motion read as the front: at 1e-8 J a Brake state's fastest granules (1e-5 m/s)
    passed the lowest threshold of a 0.001 m/s piston before any wave came. At u_p = 1e-9 m/s the
    threshold (6e-12 m/s) is below any relaxed state's residual speed: refused, with no summary."""
    v_rest = impacts["brake"]["summary"]["v_rest_max"]
    assert 0 < v_rest < rest_speed_limit(0.001)  # the campaigns' weakest piston is served
    proc = run(["--law", "brake", "--P0", P0, "--u_p", 1e-9, "--dt", 2e-6, "--record_interval", 2e-5], workdir,
               check=False)
    assert proc.returncode == 1 and "is not at rest for u_p = 1e-09 m/s" in proc.stderr, proc.stderr[-2000:]
    assert "JamParams.ke_max" in proc.stderr
    assert not list((workdir / "runs").glob("*u_p=1e-09mps*/summary.json"))


def test_a_channel_of_another_material_has_its_masses_and_contact_law(impacts, tmp_path, monkeypatch):
    """The Hertz state of the same fill in a material with an eighth of brass's modulus and twice
    its density (a test material): the key names it, the manifest records it, each granule weighs
    twice its brass mass (the BrakeMat's density is the material's) and every granule
    contact follows Hertz's law with the material's E* (and its F_y), at overlaps about 8^(2/3) = 4
    times brass's (d ~ (F / E*)^(2/3) at forces of the same scale)."""
    import contact_law.brake
    from contact_law import Material, Pair
    from protocol.store import state_is_done
    materials = tmp_path / "materials"
    materials.mkdir()
    soft = {**Material.brass260().as_dict(), "young": 115e9 / 8, "density": 2 * 8530.0}
    (materials / "soft.json").write_text(json.dumps({"source": "a test material", **soft}))
    proc = subprocess.run([str(YADE), "-n", "-j1", "-x", str(DRIVERS / "other_material.py"), str(materials), *SMALL,
                           "--law", "hertz", "--P0", str(P0), "--jam_only", "--material", "soft",
                           "--states", str(tmp_path / "states")], cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    brass_key = impacts["hertz"]["summary"]["key"].split("~u_p=")[0]
    state = tmp_path / "states" / (brass_key + "~mat=soft")
    manifest = json.loads((state / "manifest.json").read_text())
    assert manifest["params"]["material"] == "soft" and manifest["material"]["values"] == soft
    monkeypatch.setattr(contact_law.brake, "MATERIALS_DIR", materials)
    channel = Channel(n_granules=275, length=0.8, width=0.4, seed=3)  # SMALL
    assert state_is_done(state, JamParams(P0=P0, law="hertz", material="soft", channel=channel))
    assert manifest["report"]["elastic"]["P0"] == pytest.approx(P0, rel=0.02)
    ours, brass = np.load(state / "network.npz"), np.load(impacts["hertz"]["dir"].parents[1] / "states" / brass_key / "network.npz")
    assert np.array_equal(ours["radius"], brass["radius"])
    assert np.allclose(ours["mass"], 2 * brass["mass"], rtol=1e-14, atol=0)
    # every granule contact follows the Hertz law of the material's own pair constants
    between = np.minimum(ours["contact_id1"], ours["contact_id2"]) >= FIRST_GRANULE
    r1, r2 = (ours["radius"][ours[f"contact_id{k}"][between] - FIRST_GRANULE] for k in (1, 2))
    pairs = [Pair.of(Material(**soft), a, b) for a, b in zip(r1, r2)]
    d, F = ours["contact_d"][between], ours["contact_F"][between]
    assert len(d) > 300
    assert np.allclose(F, [float(p.hertz(x)) for p, x in zip(pairs, d)], rtol=1e-9, atol=0)
    assert np.allclose(ours["contact_F_y"][between], [p.F_y for p in pairs], rtol=1e-12, atol=0)
    # at the same P0 the contacts carry forces of the same scale, at about 8^(2/3) = 4 times the
    # overlap (4.28 measured: the two jams' networks differ in their weakest contacts)
    assert 3.5 < np.median(d) / np.median(brass["contact_d"]) < 5


def yade_batch(tmp_path, header, line):
    """yade_scripts/run.py through yade-batch on a one-line table; (the batch's process, the run's summary)."""
    table = tmp_path / "table.txt"
    table.write_text(f"description P0 u_p law n_granules length width seed record_interval far_zone {header}\n{line}\n")
    proc = subprocess.run([str(ROOT / "bin" / "yade-batch"), "--job-threads=1", "--log", str(tmp_path / "@.log"),
                           str(table), str(ROOT / "yade_scripts" / "run.py")],
                          cwd=tmp_path, capture_output=True, text=True, timeout=900)
    (summary,) = (tmp_path / "runs").glob("*/summary.json")
    return proc, json.loads(summary.read_text())


def test_yade_batch_runs_a_table_line(tmp_path):
    """The same script through yade-batch and a parameter table (what campaigns emit)."""
    proc, s = yade_batch(tmp_path, "", "small 100e3 10.0 'brake' 275 0.8 0.4 3 2e-5 0.1")
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert s["status"] == "ok" and s["u_p"] == 10.0 and s["P0"] == pytest.approx(100e3, rel=0.02)


def listening_ports(pid):
    """TCP ports on which process `pid` listens (its socket inodes against /proc/net/tcp{,6})."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    ports = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] == "0A" and fields[9] in inodes:  # 0A: LISTEN
                ports.add(int(fields[1].rsplit(":", 1)[1], 16))
    return ports


@pytest.mark.parametrize("servers", [False, True])
def test_yade_started_by_the_project_listens_on_no_port(tmp_path, servers):
    """YADE opens a TCP Python prompt and an XML-RPC server on every address at start; campaign,
    benchmark and test runs start without them (YADE_SERVERS=1 keeps them, for interactive use)."""
    ready = tmp_path / "ready"
    env = {**os.environ, "YADE_SERVERS": "1" if servers else "0"}
    proc = subprocess.Popen([str(YADE), "-n", "-j1", "-x", str(DRIVERS / "idle.py"), str(ready), "60"],
                            cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        deadline = time.time() + 120
        while not ready.exists() and time.time() < deadline and proc.poll() is None:
            time.sleep(0.1)
        assert ready.exists(), proc.stdout.read() if proc.poll() is not None else "not started"
        ports = listening_ports(proc.pid)
    finally:
        proc.kill()
        proc.wait()
    if servers:
        assert len(ports) >= 2 and any(p >= 21000 for p in ports)  # the check sees the servers
    else:
        assert ports == set()


def test_a_weak_piston_stops_at_the_far_wall_and_gives_a_positive_speed(workdir):
    """At u_p = 0.005 m/s the fixed 0.005 m/s threshold never moved: the run went to t_max, the wave
    reflected, and v_s came out negative with status ok. Thresholds now scale with u_p."""
    from postprocess.run.measures import analyse
    proc = run(["--law", "hertz", "--P0", P0, "--u_p", 0.005, "--dt", 2e-6, "--record_interval", 2e-5,
                "--far_zone", 0.1], workdir)
    s = summary_of(proc)
    assert s["status"] == "ok" and s["stop_reason"].startswith("front"), s["stop_reason"]
    assert s["t_end"] < 0.8 / 150  # the wave (a few hundred m/s) has crossed once, not come back
    row = analyse(workdir / "runs" / s["key"])
    assert 150 < row["v_s"] < 600 and row["v_s_err"] < 0.05 * row["v_s"]


def test_a_run_stopped_at_the_laws_range_is_a_result_to_yade_batch(tmp_path):
    """yade-batch counted every beyond-law run (analysed and flagged by design) as FAILED."""
    proc, s = yade_batch(tmp_path, "overlap_limit", "tight 100e3 20.0 'brake' 275 0.8 0.4 3 2e-5 0.1 0.01")
    assert s["status"] == "beyond-law"
    assert proc.returncode == 0 and "FAILED" not in proc.stdout, proc.stdout[-2000:] + proc.stderr[-2000:]


def test_two_processes_on_one_run_do_not_collide(impacts, workdir):
    """Fixed temporary names and no lock: two writers of one run directory overwrote each other.
    The second now waits for the first and reuses its run."""
    args = ["--law", "hertz", "--P0", P0, "--u_p", 30, "--dt", 1e-6, "--record_interval", 2e-5, "--far_zone", 0.1]
    cmd = [str(YADE), "-n", "-j1", "-x", "yade_scripts/run.py", *SMALL, "--states", str(workdir / "states"),
           "--runs", str(workdir / "runs"), *map(str, args)]
    procs = [subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]
    outs = [p.communicate(timeout=900) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], outs
    assert sum("run: reusing" in out for out, _ in outs) == 1
    (directory,) = (workdir / "runs").glob("*u_p=30mps~dt=1e-06~rec=2e-05*")
    assert sorted(p.name for p in directory.iterdir()) == [".lock", "log.txt", "params.json", "series.npz",
                                                           "summary.json"]
    assert summary_of(subprocess.CompletedProcess([], 0, outs[0][0], ""))["key"] == directory.name


def test_records_are_taken_at_one_instant_so_the_balance_converges_at_second_order(workdir):
    """Records were labelled t_{n+1} with W, U, E_p of t_n and KE of t_{n+1/2}: an O(dt/t) bias in
    W = dKE + dU + dE_p (measured on this run: 4.7e-3 at dt = 2e-6 s, 1.1e-3 at 5e-7 s, first
    order). Taken at one instant, the leapfrog's balance is second order (7.8e-5 and 4.7e-6)."""
    worst = {}
    for dt in (2e-6, 5e-7):
        s = summary_of(run(["--law", "hertz", "--P0", P0, "--u_p", 10, "--dt", dt, "--record_interval", 2e-5,
                            "--far_zone", 0.1], workdir))
        series = np.load(workdir / "runs" / s["key"] / "series.npz")
        W = series["W"]
        stored = (series["KE"] - series["KE"][0]) + (series["U"] - series["U"][0]) + series["E_p"]
        late = W > 0.2 * W[-1]
        worst[dt] = np.max(np.abs(W[late] - stored[late]) / W[late])
        assert np.allclose(np.diff(series["t"]), 2e-5, rtol=1e-9)  # records every interval, at t = k * interval
    assert worst[2e-6] < 4e-4
    assert worst[2e-6] / worst[5e-7] > 8  # (2e-6 / 5e-7)^2 = 16 for second order, 4 for first


def test_a_script_run_with_x_starts_without_ipython_and_imports_the_real_one(tmp_path):
    """YADE imports IPython and builds its shell at start, which a script run with -x never uses;
    the project's start leaves both out, yet the script's own `import IPython` is the real package
    and YADE has read its true version."""
    out = tmp_path / "seen.json"
    run_yade(DRIVERS / "ipython_seen.py", out)
    seen = json.loads(out.read_text())
    version = importlib.metadata.version("ipython")
    assert seen["before"] == []
    assert seen["file"].endswith("IPython/__init__.py") and seen["version"] == version
    assert seen["shell"] == "IPython.terminal.embed.InteractiveShellEmbed"
    major, minor = version.split(".")[:2]
    assert seen["yade_sees"] == int(major) * 100 + int(minor)


def test_yade_without_x_gives_the_ipython_prompt(tmp_path):
    """Without -x, the prompt is IPython's: a line typed in is evaluated there."""
    proc = subprocess.run([str(YADE), "-n", "-j1"], cwd=ROOT, input="print(6 * 7)\nexit()\n",
                          capture_output=True, text=True, timeout=300)
    assert "In [1]: 42" in proc.stdout, proc.stdout[-2000:] + proc.stderr[-2000:]
