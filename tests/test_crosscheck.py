"""YADE against LAMMPS (the project's build, setup/build_lammps.sh) and against YADE's own Hertz law."""

import json
import math
import subprocess

import numpy as np
import pytest

from conftest import ROOT, YADE
from contact_law import Material, Pair
from crosscheck.compare import compare
from crosscheck.lammps_run import LMP, NO_FRICTION, Impact, run as lammps_run, write_data

BRASS = Material.brass260()
R = 0.01


def lammps_forces(tmp_path, network, extra, wall_E):
    """`run 0` on a data file: mass of atom 1 and the x, y forces on atoms 1 and 2."""
    write_data(network, tmp_path / "data.lmp")
    law = NO_FRICTION
    script = "\n".join([
        "units si", "dimension 2", "boundary f f p", "atom_style sphere", "atom_modify map array",
        "comm_modify vel yes", "read_data data.lmp", "pair_style granular",
        f"pair_coeff * * hertz/material {BRASS.young!r} 0.0 {BRASS.poisson!r} {law}", *extra,
        f"fix w all wall/gran/region granular hertz/material {wall_E!r} 0.0 {BRASS.poisson!r} {law} region floor",
        "variable m equal mass[1]", "variable f1x equal fx[1]", "variable f1y equal fy[1]",
        "variable f2x equal fx[2]", "thermo_style custom step v_m v_f1x v_f1y v_f2x",
        "thermo_modify format float %.17g", "run 0"])
    (tmp_path / "in.test").write_text(script + "\n")
    out = subprocess.run([LMP, "-in", "in.test", "-log", "none"], cwd=tmp_path, capture_output=True,
                         text=True, check=True).stdout.splitlines()
    values = out[[i for i, l in enumerate(out) if l.split()[:1] == ["Step"]][0] + 1].split()
    return [float(v) for v in values[1:]]


def two_atoms(x2, y1, y2):
    mass = np.full(2, BRASS.density * 4 / 3 * math.pi * R**3)
    return {"x": np.array([0.0, x2]), "y": np.array([y1, y2]), "radius": np.full(2, R), "mass": mass,
            "faces": np.array([-0.5, 0.5, 0.0, 1.0])}


def test_lammps_pair_force_mass_and_wall_modulus(tmp_path):
    d = 1e-5
    pair = Pair.of(BRASS, R, R)
    floor = ["region floor plane 0 0 0 0 1 0 side in"]
    # two atoms overlapping by d, far from the floor
    m, f1x, _, f2x = lammps_forces(tmp_path, two_atoms(2 * R - d, 0.5, 0.5), floor, BRASS.young)
    assert m == pytest.approx(BRASS.density * 4 / 3 * math.pi * R**3, rel=1e-12)  # 3D mass in a 2D run
    assert f2x == pytest.approx(float(pair.hertz(d)), rel=1e-9) and f1x == pytest.approx(-f2x, rel=1e-12)
    # one atom on the floor, overlapping by d: the wall, given E itself, is Hertz with E* and R* = R
    # (LAMMPS 20220106 took E/(2(1-nu)) there; 20250204 takes E/(2(1-nu^2)), as the study)
    wall = Pair.of(BRASS, R)
    _, _, f1y, _ = lammps_forces(tmp_path, two_atoms(0.3, R - d, 0.5), floor, BRASS.young)
    assert f1y == pytest.approx(float(wall.hertz(d)), rel=1e-9)


def test_data_file_round_trips_positions_radii_masses(tmp_path):
    rng = np.random.default_rng(1)
    r = rng.choice([0.01, 0.02], 50)
    net = {"x": rng.uniform(0, 1, 50), "y": rng.uniform(0, 0.4, 50), "radius": r,
           "mass": BRASS.density * 4 / 3 * math.pi * r**3 * rng.uniform(0.9, 1.1, 50),
           "faces": np.array([0.0, 1.0, 0.0, 0.4])}
    write_data(net, tmp_path / "data.lmp")
    lines = (tmp_path / "data.lmp").read_text().splitlines()
    rows = np.array([l.split() for l in lines[lines.index("Atoms # sphere") + 2:]], dtype=float)
    assert np.array_equal(rows[:, 0], np.arange(1, 51))
    assert np.array_equal(rows[:, 4], net["x"]) and np.array_equal(rows[:, 5], net["y"])
    assert np.array_equal(rows[:, 2] / 2, net["radius"])
    assert np.allclose(rows[:, 3] * 4 / 3 * math.pi * (rows[:, 2] / 2) ** 3, net["mass"], rtol=1e-15)


@pytest.fixture(scope="module")
def small_hertz_run(tmp_path_factory):
    work = tmp_path_factory.mktemp("xc")
    args = ["--n_granules", 275, "--length", 0.8, "--width", 0.4, "--seed", 3, "--law", "hertz", "--P0", 100e3,
            "--u_p", 10, "--record_interval", 2e-5, "--far_zone", 0.1, "--states", work / "states",
            "--runs", work / "runs"]
    subprocess.run([str(YADE), "-n", "-j1", "-x", "yade_scripts/run.py", *map(str, args)], cwd=ROOT,
                   check=True, capture_output=True)
    (ydir,) = (work / "runs").glob("*")
    (sdir,) = (work / "states").glob("P0=*")  # beside them, through/: the kept paths through jamming
    return work, ydir, sdir


def test_small_channel_impact_agrees_with_lammps(small_hertz_run):
    work, ydir, sdir = small_hertz_run
    ldir = work / "lammps"
    lammps_run(sdir, Impact.twin_of(ydir), ldir, log=lambda _: None)
    c = compare(ydir, ldir)
    speeds = [k for k in c if k.startswith("v_rel_diff@")]
    assert len(speeds) >= 3 and all(abs(c[k]) < 0.01 for k in speeds)
    assert c["F_piston_rms_rel_first_half"] < 0.02
    assert abs(c["W_rel_diff"]) < 0.01 and c["KE_rms_rel"] < 0.02


def test_plugin_elastic_switch_equals_yade_hertz_mindlin(small_hertz_run, tmp_path):
    _, _, sdir = small_hertz_run
    out = tmp_path / "hertz.json"
    subprocess.run([str(YADE), "-n", "-j1", "-x", "crosscheck/yade_hertz.py", str(sdir), str(out)], cwd=ROOT,
                   check=True, capture_output=True)
    r = json.loads(out.read_text())
    assert r["common"] == r["contacts_plugin"] == r["contacts_mindlin"] > 400
    assert r["max_rel_diff_granules"] < 1e-12
    assert r["max_rel_diff_walls"] < 1e-7  # YADE's hertzian walls: R* = R (1 - 1e-8)


def pressed_chain(n=20, squeeze=1e-5):
    """A chain touching the piston, pressed into the right wall and onto the bottom, under a top wall
    it does not touch: LAMMPS's `wall/gran ... yplane lo hi` pair applies only the nearer of its two
    walls to an atom, the same physics as two region walls while no atom touches both (as in every
    channel, at least two big diameters wide)."""
    x = R - squeeze + np.arange(n) * (2 * R - squeeze)
    y = np.full(n, R - squeeze / 2)
    x_right = x[-1] + R - squeeze
    return {"x": x, "y": y, "radius": np.full(n, R), "mass": np.full(n, BRASS.density * 4 / 3 * math.pi * R**3),
            "faces": np.array([0.0, x_right, 0.0, 4 * R])}


def test_fixed_walls_as_planes_integrate_the_same_impact_as_regions(tmp_path):
    """The fixed walls as wall/gran planes (1.2x faster than regions) must give the cross-check
    input's physics, step by step."""
    from crosscheck.lammps_run import input_script
    network = pressed_chain()
    energies = {}
    for walls in ("region", "plane"):
        directory = tmp_path / walls
        directory.mkdir()
        write_data(network, directory / "data.lmp")
        script = input_script(network, BRASS, 20.0, 1e-7, 3000, 1000, skin=2e-3, fixed_walls=walls)
        assert ("region right" in script) == (walls == "region") and ("xplane NULL" in script) == (walls == "plane")
        (directory / "in.impact").write_text(script)
        subprocess.run([LMP, "-in", "in.impact", "-log", "none", "-screen", "none"], cwd=directory, check=True)
        energies[walls] = np.loadtxt(directory / "forces.txt")
    assert energies["region"][-1, 1] > 0 and energies["region"][-1, 2] > 0  # the piston pushes the chain
    assert np.array_equal(energies["region"], energies["plane"])  # piston force and KE, every step
    with pytest.raises(ValueError, match="fixed_walls"):
        input_script(network, BRASS, 20.0, 1e-7, 10, 10, skin=2e-3, fixed_walls="box")


def test_the_benchmarks_fastest_lammps_input_integrates_the_cross_check_impact(tmp_path):
    """The benchmark's LAMMPS baseline (planes, the neighbour list checked every 10 steps, no spin
    integration, no enforce2d) gives the cross-check input's kinetic energy at every step, to
    round-off, with no dangerous neighbour build; the options' defaults are the cross-check input."""
    from benchmarks.throughput import BASELINE, LAMMPS_INPUTS
    from crosscheck.lammps_run import input_script
    network = pressed_chain()
    default = input_script(network, BRASS, 20.0, 1e-7, 3000, 1000, skin=2e-3)
    for line in ("neigh_modify delay 0 every 1 check yes", "fix integrate all nve/sphere", "fix plane all enforce2d",
                 "region piston contacts", "fix out all ave/time 1 1 1 c_fp c_ke file forces.txt\n", "dump frames"):
        assert line in default
    energies, logs = {}, {}
    for name in ("region", BASELINE):
        directory = tmp_path / name
        directory.mkdir()
        write_data(network, directory / "data.lmp")
        script = input_script(network, BRASS, 20.0, 1e-7, 6000, 1000, skin=2e-3, precise=True, frames=False,
                              **LAMMPS_INPUTS[name][1])
        (directory / "in.impact").write_text(script)
        subprocess.run([LMP, "-in", "in.impact", "-log", "log.txt", "-screen", "none"], cwd=directory, check=True)
        energies[name] = np.loadtxt(directory / "forces.txt")[:, -1]  # KE, the last column
        logs[name] = (directory / "log.txt").read_text()
    assert "every 10" in logs[BASELINE] and "fix integrate all nve\n" in logs[BASELINE]
    builds = int(logs[BASELINE].split("Neighbor list builds = ")[1].split()[0])
    assert builds >= 3 and "Dangerous builds = 0" in logs[BASELINE]  # the chain moves: the list is rebuilt
    ke = energies["region"]
    assert ke[-1] > 0
    late = ke > 1e-3 * ke.max()
    assert np.max(np.abs(energies[BASELINE][late] / ke[late] - 1)) < 1e-12


def test_a_missing_lammps_is_named_with_the_target_that_builds_it(monkeypatch, tmp_path, capsys):
    from crosscheck import __main__ as crosscheck_main, lammps_run as lr
    monkeypatch.setattr(lr, "LMP", tmp_path / "no-lmp")
    for main in (crosscheck_main.main, lambda argv: lr.main([str(tmp_path), str(tmp_path / "out"), "--u_p", "1",
                                                              "--t_end", "1e-3"])):
        with pytest.raises(SystemExit) as stop:
            main([])
        message = str(stop.value)
        assert "LAMMPS" in message and "make lammps" in message and len(message.splitlines()) == 1


def test_a_failed_lammps_run_leaves_nothing_in_runs(monkeypatch, tmp_path):
    """LAMMPS stopping on an error: the message carries its log's last lines, and neither the run
    directory nor its hidden working copy is left behind."""
    from crosscheck import lammps_run as lr
    state = tmp_path / "state"
    state.mkdir()
    np.savez(state / "network.npz", **pressed_chain())
    impact = lr.Impact("hertz", 10.0, 1e-7, 100, 1e-5, 1.0, BRASS, {}, 1e5, 1e5, "test")
    monkeypatch.setattr(lr, "input_script", lambda *a, **k: "units si\nnot_a_command\n")
    out = tmp_path / "runs" / "run"
    with pytest.raises(RuntimeError, match="not_a_command"):
        lr.run(state, impact, out, log=lambda _: None)
    assert list((tmp_path / "runs").iterdir()) == []
