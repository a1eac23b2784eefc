"""The impact's step on arrays (yade_scripts/ArrayStep.hpp) against the scenes' own step
(tests/yade_drivers/array_step.py): short impacts on a small random channel that make, yield, unload
and break contacts, from the same start. Only the order in which a granule's forces are summed
differs, so the two agree to round-off at first; the collisions then amplify it, tenfold or more
every 500 steps here, so later snapshots are held to looser bounds. The contacts are the same pairs
at every snapshot, and the histories handed over from the scene's own step carry on."""

import numpy as np
import pytest

from conftest import run_driver

CASES = ("brake", "hertz", "handed_over", "damped")
ENERGIES = ("U", "E_p_total", "E_p_now", "W")


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    return run_driver(tmp_path_factory, "array_step")


def pairs(snapshot):
    c = snapshot["contacts"]
    return sorted(zip(c["id1"], c["id2"]))


def contact_table(snapshot):
    """The contacts' arrays in the order of (id1, id2)."""
    c = snapshot["contacts"]
    order = np.lexsort((c["id2"], c["id1"]))
    return {k: np.asarray(v)[order] for k, v in c.items()}


def relative(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    scale = np.max(np.abs(b)) if b.size else 0.0
    return float(np.max(np.abs(a - b)) / scale) if scale > 0 else float(np.max(np.abs(a - b), initial=0.0))


@pytest.mark.parametrize("case", CASES)
def test_the_same_contacts_at_every_snapshot(results, case):
    yade, arrays = results[case]["yade"]["snapshots"], results[case]["arrays"]["snapshots"]
    assert len(pairs(yade[-1])) > 15  # a packing in contact, not a gas
    for mine, theirs in zip(arrays, yade):
        assert pairs(mine) == pairs(theirs)
        assert mine["counts"]["n_contacts"] == theirs["counts"]["n_contacts"]
        assert mine["counts"]["n_new"] == theirs["counts"]["n_new"]
        c = mine["contacts"]  # the array step lists its contacts in the order of (id1, id2)
        assert list(zip(c["id1"], c["id2"])) == pairs(mine)


@pytest.mark.parametrize("case", CASES)
def test_round_off_at_first(results, case):
    """After 500 and 1,000 steps: every position, velocity, force and energy to 1e-12 of its scale."""
    for k in (0, 1):
        mine, theirs = results[case]["arrays"]["snapshots"][k], results[case]["yade"]["snapshots"][k]
        for key in ("pos", "vel", "force", "piston_force", "piston_x", *ENERGIES, "critical_dt", "kn_max"):
            assert relative(mine[key], theirs[key]) <= 1e-12, (k, key)
        a, b = contact_table(mine), contact_table(theirs)
        for key in ("d", "F", "d_max", "F_max", "E_p", "F_y", "kn", "nx", "ny"):
            assert relative(a[key], b[key]) <= 1e-12, (k, key)
        assert np.array_equal(a["yielded"], b["yielded"])


@pytest.mark.parametrize("case", CASES[:3])
def test_the_energies_agree_after_3000_steps(results, case):
    """The chaos of the collisions has grown round-off by 1e5 here; a wrong force would give O(1)."""
    mine, theirs = results[case]["arrays"]["snapshots"][-1], results[case]["yade"]["snapshots"][-1]
    for key in ENERGIES:
        assert relative(mine[key], theirs[key]) <= 1e-7, key
    assert relative(mine["pos"], theirs["pos"]) <= 1e-7


@pytest.mark.parametrize("case", CASES)
def test_a_record_reads_from_the_arrays_what_the_bodies_would_give(results, case):
    """granuleData of the array step is ImpactProbe's of the published bodies, to the bit; the
    walls published alone give the piston force the full publication gives."""
    snapshots = results[case]["arrays"]["snapshots"]
    for snap in snapshots:
        assert snap["granules_from_step"] == snap["granules_from_bodies"]
        assert snap["walls_alone_piston_force"] == snap["piston_force"]
    assert any(snap["piston_force"] != 0 for snap in snapshots)  # the piston pushes granules


def test_the_laws_dissipate_as_they_should(results):
    for step in ("yade", "arrays"):
        assert results["hertz"][step]["snapshots"][-1]["E_p_total"] == 0
        assert results["brake"][step]["snapshots"][-1]["E_p_total"] > 0
        # the history handed over: contacts that were loaded before carry their E_p
        assert results["handed_over"][step]["snapshots"][0]["E_p_now"] > 0


def test_damping_takes_the_energy_the_undamped_step_keeps(results):
    """Cundall's damping (0.7) on both steps: of the piston's work from 500 to 3,000 steps, the
    undamped packing keeps all but 0.06% as kinetic, elastic and plastic energy (the step's
    round-off of the balance), the damped one loses 83% to the damping; each step's motion is the
    other's to round-off (test_round_off_at_first). Damping's sign switches grow the round-off
    faster (a hundredfold every 500 steps, against tenfold undamped): the two steps agree to 1e-7
    after 2,000 steps."""
    mine, theirs = results["damped"]["arrays"]["snapshots"][3], results["damped"]["yade"]["snapshots"][3]
    for key in ("pos", *ENERGIES):
        assert relative(mine[key], theirs[key]) <= 1e-7, key
    mass = np.asarray(results["brake"]["arrays"]["snapshots"][0]["granules_from_step"]).reshape(8, -1)[6]

    def lost(snapshots):  # the share of the piston's work not in the granules' energies
        def held(snap):
            return 0.5 * float(np.sum(mass * np.sum(np.square(snap["vel"]), axis=1))) + snap["U"] + snap["E_p_total"]
        first, last = snapshots[0], snapshots[-1]
        return 1 - (held(last) - held(first)) / (last["W"] - first["W"])
    for step in ("yade", "arrays"):
        assert abs(lost(results["brake"][step]["snapshots"])) < 2e-3
        assert lost(results["damped"][step]["snapshots"]) > 0.5


def test_a_scene_given_back_holds_what_the_array_step_held(results):
    """After leave_array_step the scene's interactions are the array step's contacts (the same
    pairs, overlaps, forces, stiffnesses, histories and yield flags, to the bit), the granules have
    not moved in the step of zero length that made them, and the law carries the dissipation."""
    at = results["given_back"]["left"]["at_hand_back"]
    held, scene = at["held"], at["scene"]
    assert len(held["id1"]) > 15 and any(held["yielded"])
    for key in ("id1", "id2", "d", "F", "d_max", "F_max", "E_p", "F_y", "kn", "yielded", "nx", "ny"):
        assert scene[key] == held[key], key
    assert at["granules_scene"] == at["granules_held"]
    assert at["E_p_total"][0] == at["E_p_total"][1] > 0


def test_a_scene_given_back_steps_on_as_the_array_step_would(results):
    """500 steps on YADE's engines after the hand-back against 500 more on the array step: to
    round-off, as the two steps agree from one start; a history lost or mangled in the hand-back (d_R,
    Rbar, W_L read by the unloading branch) would part them at once."""
    left, stayed = results["given_back"]["left"], results["given_back"]["stayed"]
    for key in ("pos", "vel", *ENERGIES[:3]):
        assert relative(left[key], stayed[key]) <= 1e-12, key


def test_the_verlet_list_was_made_anew_and_histories_carried_across(results):
    for case in CASES:
        assert results[case]["arrays"]["rebuilds"] >= 5  # each one hands every contact's history on


def test_what_the_array_step_does_not_do_is_refused_by_name(results):
    r = results["refusals"]
    assert r["other damping"].startswith("ArrayStep: the integrator has damping 0.3 or gravity (0.0, 0.0, 0.0); "
                                         "the array step was asked for damping 0")
    assert r["no granule"].startswith("ArrayStep.adopt: the scene has no granule")
    assert r["other material"] == "ArrayStep.adopt: body 7 has another material than the granules"
    assert r["energy tracking"].startswith("ArrayStep: O.trackEnergy is on")
