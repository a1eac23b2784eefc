"""Shared helpers: the project root on sys.path, running scripts inside the project's YADE,
synthetic run directories for the analysis, and the smoke campaign made once by `make campaign`."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
YADE = ROOT / "bin" / "yade"
DRIVERS = Path(__file__).with_name("yade_drivers")
sys.path.insert(0, str(ROOT))


def run_yade(script, *args, threads=1, timeout=1200):
    """Run `bin/yade -n -x script args` and fail with its output if it fails."""
    if not YADE.exists():
        pytest.fail(f"{YADE} is missing: run `make setup` first")
    cmd = [str(YADE), "-n", "-j", str(threads), "-x", str(script), *map(str, args)]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout)
    if proc.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} exited {proc.returncode}\n--- stdout\n"
                             f"{proc.stdout[-4000:]}\n--- stderr\n{proc.stderr[-4000:]}")
    return proc


def run_driver(tmp_path_factory, driver, *experiments, threads=1):
    """Run a YADE driver of tests/yade_drivers that writes its results as JSON; return them."""
    out = tmp_path_factory.mktemp(driver) / "out.json"
    run_yade(DRIVERS / f"{driver}.py", out, *experiments, threads=threads)
    return json.loads(out.read_text())


def write(root, name, text=""):
    """A file of a synthetic source tree (root/name), its folders made."""
    path = root / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


def synthetic_state_dir(directory, length, width):
    """A state directory with what the runs read of it: network.npz with the walls' faces
    (x_left, x_right, y_bottom, y_top) of a jammed channel length x width."""
    directory.mkdir(parents=True, exist_ok=True)
    np.savez(directory / "network.npz", faces=np.array([0.0, length, 0.0, width]))
    return directory


def synthetic_run_dir(directory, width, u_p, jammed_width=None, **series):
    """A run directory as postprocess.run.records.RunDirectory reads it: series.npz, the params it uses
    and its state (directory/state), jammed to jammed_width (default: the nominal width)."""
    np.savez(directory / "series.npz", **series)
    state = synthetic_state_dir(directory / "state", 4.0, width if jammed_width is None else jammed_width)
    params = {"state": {"channel": {"width": width, "d_big": 0.04}}, "impact": {"u_p": u_p}, "state_dir": str(state)}
    (directory / "params.json").write_text(json.dumps(params))
    return directory


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    """Over several processes (pytest-xdist, `--dist loadgroup`, as `make test` runs), a test file
    stays on one process, so its module fixtures are made once; the files that use the smoke
    campaign share one process, so the campaign is made once."""
    if not config.pluginmanager.hasplugin("xdist"):
        return
    sharing = {item.module.__name__ for item in items if "smoke" in item.fixturenames}
    for item in items:
        module = item.module.__name__
        item.add_marker(pytest.mark.xdist_group("smoke" if module in sharing else module))


@pytest.fixture(scope="session")
def smoke(tmp_path_factory):
    """`make campaign CAMPAIGN=smoke` into a fresh WORK, once for the session: the campaign tests
    and the live SLURM test (which compares its summary with this one) share it."""
    work = tmp_path_factory.mktemp("work")
    env = {**os.environ, "MAKEFLAGS": ""}
    proc = subprocess.run(["make", "--no-print-directory", "campaign", "CAMPAIGN=smoke", f"WORK={work}", "JOBS=1"],
                          cwd=ROOT, capture_output=True, text=True, env=env, timeout=3600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return work, proc
