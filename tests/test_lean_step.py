"""The scenes' lean step against YADE's own: the plugin's normal-only geometry
(Ig2_*_NormalScGeom) and SphereNewtonIntegrator must give the numbers of Ig2_*_ScGeom and
NewtonIntegrator to the bit, on short impacts that make, load, yield and break contacts
(tests/yade_drivers/lean_step.py)."""

import numpy as np
import pytest

from conftest import run_driver

CASES = ("brake", "hertz_damped", "brake_free_spin", "brake_not_hertzian")
CONTACTS = ("face", "edge", "corner", "inside", "turned face", "turned inside", "spheres")
STATE = ("pos", "vel", "ori", "angVel", "force")


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    return run_driver(tmp_path_factory, "lean_step")


@pytest.mark.parametrize("case", CASES)
def test_lean_step_gives_yade_steps_numbers_to_the_bit(results, case):
    lean, yade = results[case]["lean"], results[case]["yade"]
    assert lean["type"] == "SphereNewtonIntegrator" and yade["type"] == "NewtonIntegrator"
    assert lean["functors"] == ["Ig2_Sphere_Sphere_NormalScGeom", "Ig2_Box_Sphere_NormalScGeom"]
    assert yade["functors"] == ["Ig2_Sphere_Sphere_ScGeom", "Ig2_Box_Sphere_ScGeom"]
    for key in STATE:
        assert np.array_equal(np.asarray(lean[key]), np.asarray(yade[key])), key
    assert lean["contacts"].keys() == yade["contacts"].keys()
    for key, values in lean["contacts"].items():
        assert np.array_equal(np.asarray(values), np.asarray(yade["contacts"][key])), key
    assert lean["plastic"] == yade["plastic"]
    assert (lean["visited"], lean["real"], lean["contacts_seen"]) == (yade["visited"], yade["real"], yade["contacts_seen"])


@pytest.mark.parametrize("case", CASES)
def test_the_impacts_exercise_what_the_lean_step_skips(results, case):
    run = results[case]["lean"]
    assert run["visited"] > run["real"] > 50  # potential interactions, as in the channel
    assert run["contacts_seen"] > run["real"]  # contacts were broken
    walls = [i for i, (a, b) in enumerate(zip(run["contacts"]["id1"], run["contacts"]["id2"])) if min(a, b) < 4]
    assert walls  # box-sphere contacts
    assert (run["plastic"] > 0) == case.startswith("brake")
    spins = np.asarray(run["angVel"])[4:, 2]
    assert np.all(spins != 0) == (case in ("hertz_damped", "brake_free_spin"))
    if case == "brake_free_spin":  # frictionless contacts exert no torque: the spin is kept
        assert np.all(spins == 40.0)


@pytest.mark.parametrize("contact", CONTACTS)
def test_normal_geometry_is_yades_scgeom_for_single_contacts(results, contact):
    lean, yade = results["geometries"]["lean"][contact], results["geometries"]["yade"][contact]
    assert lean == yade
    assert lean["penetrationDepth"] > 0 and abs(sum(n * n for n in lean["normal"]) - 1) < 1e-15
