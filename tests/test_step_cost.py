"""The step's memory prefetch (yade_scripts/InteractionPrefetch.hpp, the loop of
SphereNewtonIntegrator) changes no number: short impacts that make, load, yield and break contacts
give the same state and contacts to the bit with the prefetch at any distance as without it, and the
contacts are those a brute-force search finds (tests/yade_drivers/prefetch.py)."""

import numpy as np
import pytest

from conftest import run_driver

DISTANCES = ("1", "3", "16", "64")
NUMBERS = ("pos", "vel", "force")


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    return run_driver(tmp_path_factory, "prefetch")


def test_the_scenes_loop_prefetches_and_the_switch_keeps_one_callback(results):
    assert results["0"]["built"] == [["InteractionPrefetch", 16]]  # scene.build gives it
    assert results["0"]["newton_default"] == 8
    assert results["0"]["callbacks"] == []
    for d in DISTANCES:
        assert results[d]["callbacks"] == [["InteractionPrefetch", int(d)]]


@pytest.mark.parametrize("distance", DISTANCES)
def test_prefetch_gives_the_same_numbers_to_the_bit(results, distance):
    mine, none = results[distance], results["0"]
    for key in NUMBERS:
        assert np.array_equal(np.asarray(mine[key]), np.asarray(none[key])), key
    assert mine["contacts"].keys() == none["contacts"].keys()
    for key, values in mine["contacts"].items():
        assert np.array_equal(np.asarray(values), np.asarray(none["contacts"][key])), key
    assert mine["plastic"] == none["plastic"] > 0
    assert mine["visited"] == none["visited"]


@pytest.mark.parametrize("distance", ("0", "16"))
def test_the_contacts_are_those_of_a_brute_force_search(results, distance):
    run = results[distance]
    assert len(run["granule_contacts"]) > 50  # a packing in contact, not a gas
    assert run["granule_contacts"] == run["brute_force"]
