"""Brake's law in LAMMPS (contact_law/lammps/, the brake granular sub-model and fix brake/contacts)
against the numpy law and the YADE plugin: a prescribed history, a granule on each kind of wall,
the restitution curve, the history a state hands over, refused materials and history files."""

import math
import subprocess

import numpy as np
import pytest

from conftest import run_driver
from contact_law import Material, Pair
from crosscheck.lammps_run import NO_FRICTION, lammps_binary, law_coefficients

BRASS = Material.brass260()
R_SMALL = 0.01
DT = 1e-6
#: the plugin's prescribed history (tests/yade_drivers/two_body.py): load, unload, reload past the
#: old maximum, unload to separation, then a fresh contact; in units of d_y, 400 steps per leg
KNOTS = (0.0, 20.0, 8.0, 35.0, 14.0, -2.0, 10.0, 3.0)
STEPS_PER_LEG = 400


def lammps(tmp_path, script: str, check=True):
    """lmp on `script` in tmp_path; the completed process (stdout and stderr as text)."""
    (tmp_path / "in.test").write_text(script)
    proc = subprocess.run([str(lammps_binary()), "-in", "in.test", "-log", "none", "-echo", "none"], cwd=tmp_path,
                          capture_output=True, text=True)
    if check and proc.returncode != 0:
        raise AssertionError(proc.stdout[-3000:] + proc.stderr[-2000:])
    return proc


def header(atoms, box=(-0.5, 0.5, -0.5, 0.5), extra=()):
    """A 2D granular scene of `atoms` (x, y, radius), brass density, Brake's law between them."""
    lines = ["units si", "dimension 2", "boundary f f p", "atom_style sphere", "atom_modify map array",
             "comm_modify vel yes", f"region box block {box[0]} {box[1]} {box[2]} {box[3]} -0.1 0.1",
             "create_box 1 box"]
    for x, y, r in atoms:
        lines.append(f"create_atoms 1 single {x!r} {y!r} 0.0 units box")
    lines += [f"set atom {k + 1} diameter {2 * r!r}" for k, (_, _, r) in enumerate(atoms)]
    lines += [f"set group all density {BRASS.density!r}", "pair_style granular",
              f"pair_coeff * * {law_coefficients('brake', BRASS)}", "neighbor 0.001 bin",
              "neigh_modify delay 0 every 1 check yes", f"timestep {DT!r}", *extra]
    return lines


def piecewise(knots, unit, steps_per_leg):
    """An equal-style expression of `step`: the overlap along straight legs between knots."""
    terms = []
    for k, (a, b) in enumerate(zip(knots[:-1], knots[1:])):
        s0 = k * steps_per_leg
        terms.append(f"(step>{s0})*(step<={s0 + steps_per_leg})*({a * unit!r}+{(b - a) * unit!r}*(step-{s0})/{steps_per_leg})")
    return "+".join(terms)


def prescribed(tmp_path, wall=None):
    """Granule 2 (or the only granule, on a wall) driven along the plugin's history by fix move;
    per step: the overlap, the force on the fixed granule (or the wall's on the granule), E_p, U."""
    pair = Pair.of(BRASS, R_SMALL, R_SMALL if wall is None else math.inf)
    steps = STEPS_PER_LEG * (len(KNOTS) - 1)
    overlap = piecewise(KNOTS, pair.d_y, STEPS_PER_LEG)
    if wall is None:
        lines = header([(0.0, 0.0, R_SMALL), (2 * R_SMALL, 0.0, R_SMALL)])
        lines += ["group mover id 2", f"variable dx equal -({overlap})",
                  "variable d equal 2*radius[1]-(x[2]-x[1])", "variable F equal -fx[1]"]
    else:
        lines = header([(0.0, R_SMALL, R_SMALL)])
        walls = {"plane": f"fix wall all wall/gran granular {law_coefficients('brake', BRASS)} yplane 0.0 NULL",
                 "region": "region floor plane 0 0 0 0 1 0 side in\n"
                           f"fix wall all wall/gran/region granular {law_coefficients('brake', BRASS)} region floor"}
        lines += ["group mover id 1", walls[wall], f"variable dx equal -({overlap})",
                  "variable d equal radius[1]-y[1]", "variable F equal fy[1]"]
    lines[lines.index("neighbor 0.001 bin"):lines.index("neighbor 0.001 bin")] = ["fix brake all brake/contacts"]
    move = "v_zero v_dx NULL" if wall else "v_dx v_zero NULL"
    lines += ["variable zero equal 0.0", f"fix mv mover move variable {move} NULL NULL NULL",
              "fix out all ave/time 1 1 1 v_d v_F f_brake[1] f_brake[2] f_brake[3] file out.txt format ' %.17g'",
              f"run {steps}"]
    lammps(tmp_path, "\n".join(lines) + "\n")
    step, d, F, E_p, U, contacts = np.loadtxt(tmp_path / "out.txt").T
    d = np.where(d > 0, d, 0.0)
    return pair, step[1:], d[1:], F[1:], E_p[1:], U[1:], contacts[1:]


@pytest.mark.parametrize("wall", [None, "plane", "region"])
def test_prescribed_history_gives_the_numpy_forces_and_plastic_energy(tmp_path, wall):
    pair, _, d, F, E_p, U, contacts = prescribed(tmp_path, wall)
    assert d.max() > 30 * pair.d_y and (d == 0).any() and (d[np.argmax(d == 0):] > 0).any()
    F_ref = pair.force(d)
    assert np.max(np.abs(F - F_ref)) <= 1e-9 * F_ref.max()
    assert np.array_equal(contacts, (d > 0).astype(float))
    # E_p of both contacts, the first since separated, against quadrature of the virgin curve
    separation = np.argmax(d == 0)
    E_first, E_second = pair.plastic_energy(d[:separation].max()), pair.plastic_energy(d[separation:].max())
    assert E_p[separation - 1] == pytest.approx(E_first, rel=1e-6)
    assert E_p[-1] == pytest.approx(E_first + E_second, rel=1e-6)
    # U: the energy of the unloading branch, 2/5 F (d - d_R)
    _, d_R, _ = pair.unloading_state(np.maximum.accumulate(np.where(np.arange(len(d)) < separation, d, 0)))
    first = slice(0, separation)
    assert np.allclose(U[first], 0.4 * F_ref[first] * np.clip(d[first] - d_R[first], 0, None),
                       rtol=1e-9, atol=1e-12 * U.max())


@pytest.fixture(scope="module")
def plugin_collisions(tmp_path_factory):
    return run_driver(tmp_path_factory, "two_body", "collisions")["collisions"]


def lammps_collision(tmp_path, v, wall):
    """The plugin's head-on impact (tests/yade_drivers/two_body.py collide) in LAMMPS."""
    gap = 1e-6
    if wall:
        lines = header([(R_SMALL + gap, 0.0, R_SMALL)], box=(-0.1, 0.5, -0.5, 0.5))
        lines += [f"fix wall all wall/gran granular {law_coefficients('brake', BRASS)} xplane 0.0 NULL",
                  f"velocity all set {-v!r} 0 0", "variable sep equal vx[1]"]
    else:
        lines = header([(-R_SMALL - gap / 2, 0.0, R_SMALL), (R_SMALL + gap / 2, 0.0, R_SMALL)])
        lines += ["group a id 1", "group b id 2", f"velocity a set {v / 2!r} 0 0", f"velocity b set {-v / 2!r} 0 0",
                  "variable sep equal vx[2]-vx[1]"]
    lines[lines.index(f"timestep {DT!r}")] = "timestep 1e-8"
    lines.insert(lines.index("pair_style granular"), "fix brake all brake/contacts")
    # run until the granules fly apart, out of contact (fix halt), at most a hundred Hertz contact times
    mass = BRASS.density * 4 / 3 * math.pi * R_SMALL**3
    m_star, R_star = (mass, R_SMALL) if wall else (mass / 2, R_SMALL / 2)
    longest = 100 * 2.87 * (m_star**2 / (R_star * BRASS.E_star**2 * v)) ** 0.2
    lines += ["fix nve all nve/sphere", "variable Ep equal f_brake[1]", "variable n equal f_brake[3]",
              "variable done equal (v_n==0)*(v_sep>0)", "fix stop all halt 10 v_done == 1 error continue",
              "thermo_style custom step v_sep v_Ep v_n", "thermo_modify format float %.17g",
              f"thermo {int(longest / 1e-8)}", f"run {int(longest / 1e-8)}", "unfix stop", "run 0 post no"]
    out = lammps(tmp_path, "\n".join(lines) + "\n").stdout.splitlines()
    loop = [i for i, l in enumerate(out) if l.startswith("Loop time")][-1]  # that of run 0, after the halt
    last = [l for l in out[:loop] if l.split() and l.split()[0].isdigit()][-1].split()
    sep, E_p, contacts = (float(x) for x in last[1:])
    assert contacts == 0, "the collision has not ended"
    return sep / v, E_p


@pytest.mark.parametrize("wall", [False, True])
def test_restitution_curve_matches_the_plugin(tmp_path, plugin_collisions, wall):
    runs = [r for r in plugin_collisions if not r["elastic"] and r["wall"] == wall]
    assert len(runs) == 6
    # the same arithmetic and the same integration (leapfrog and velocity Verlet give the same
    # positions): measured 1.4e-14 and 2.2e-13 at most, so round-off only
    for run in runs:
        e, E_p = lammps_collision(tmp_path, run["v"], wall)
        assert e == pytest.approx(run["restitution"], abs=1e-12), run["v"]
        assert E_p == pytest.approx(run["plastic_dissipation"], rel=1e-11, abs=1e-15 * run["KE_before"]), run["v"]


def handed_over(tmp_path, d, d_max, E_p, history_lines=None):
    """Two small granules at overlap d whose contact the history file says was loaded to d_max
    with E_p dissipated; one step at rest: the force, E_p total, the lines taken."""
    (tmp_path / "history.txt").write_text(history_lines or f"# a state's contact\n1 2 {d_max!r} {E_p!r}\n")
    lines = header([(0.0, 0.0, R_SMALL), (2 * R_SMALL - d, 0.0, R_SMALL)])
    lines.insert(lines.index("pair_style granular"), "fix brake all brake/contacts history history.txt")
    lines += ["variable F equal -fx[1]", "fix out all ave/time 1 1 1 v_F f_brake[1] f_brake[5] file out.txt format ' %.17g'",
              "run 3"]
    proc = lammps(tmp_path, "\n".join(lines) + "\n", check=history_lines is None)
    return proc if history_lines else np.loadtxt(tmp_path / "out.txt")


def test_a_contact_takes_its_history_from_the_state(tmp_path):
    pair = Pair.of(BRASS, R_SMALL, R_SMALL)
    d_max, d = 20 * pair.d_y, 15 * pair.d_y
    E_p = pair.plastic_energy(d_max)
    rows = handed_over(tmp_path, d, d_max, E_p)
    # on the unloading branch of d_max, not on the virgin curve at d; nothing dissipated anew
    assert rows[-1, 1] == pytest.approx(float(pair.unloading(d, d_max)), rel=1e-12)
    assert rows[-1, 1] < 0.9 * float(pair.loading(d))
    assert np.all(rows[:, 2] == 0.0) and rows[-1, 3] == 1


@pytest.mark.parametrize("line, words", [("1 2 -1e-6 0.0", "line 2"), ("1 2 x 0", "line 2"), ("1 0 1e-6 0", "line 2")])
def test_a_bad_history_line_is_refused_naming_the_file_and_line(tmp_path, line, words):
    proc = handed_over(tmp_path, 1e-6, 1e-6, 0.0, history_lines=f"# header\n{line}\n")
    assert proc.returncode != 0
    error = [l for l in (proc.stdout + proc.stderr).splitlines() if "ERROR" in l]
    assert error and "history.txt" in error[0] and words in error[0] and "tag_i tag_j d_max E_p" in error[0]


@pytest.mark.parametrize("field, value", [("young", -1.0), ("poisson", 0.5), ("sigma_y", 0.0), ("n", 1.5),
                                          ("p0", 1.0)])
def test_bad_material_is_refused_naming_the_attribute(tmp_path, field, value):
    values = {**BRASS.as_dict(), field: value}
    coefficients = " ".join(repr(values[k]) for k in ("young", "poisson", "sigma_y", "n", "p0"))
    lines = header([(0.0, 0.0, R_SMALL)])
    lines[lines.index(f"pair_coeff * * {law_coefficients('brake', BRASS)}")] = \
        f"pair_coeff * * brake {coefficients} {NO_FRICTION}"
    proc = lammps(tmp_path, "\n".join(lines + ["run 0"]) + "\n", check=False)
    error = [l for l in (proc.stdout + proc.stderr).splitlines() if l.startswith("ERROR")]
    assert proc.returncode != 0 and error and error[0].startswith(f"ERROR: brake: {field} must"), proc.stdout[-500:]
