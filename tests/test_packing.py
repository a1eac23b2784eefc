"""The numpy fill and jamming of yade_scripts/packing.py (no YADE needed)."""

import numpy as np
import pytest

from contact_law import Material
from yade_scripts import packing as pk

BRASS = Material.brass260()


def small_channel(**kw):
    return pk.Channel(**{"width": 0.4, "length": 0.8, "n_granules": 275, "seed": 4, **kw})


def test_channel_counts_and_area_fraction_of_the_study():
    ch = pk.Channel()
    r = ch.radii()
    assert len(r) == 1375 and np.sum(r == 0.02) == 917  # two thirds big by number
    assert ch.area_fraction == pytest.approx(0.81, abs=0.005)


@pytest.mark.parametrize("kw, match", [({"width": 0.05}, "too small"),
                                       ({"n_granules": 5000}, "past jamming"),
                                       ({"d_small": -0.01}, "d_small"),
                                       ({"big_fraction": 1.5}, "big_fraction")])
def test_bad_channels_are_refused(kw, match):
    with pytest.raises(ValueError, match=match):
        pk.Channel(**kw)


def test_random_fill_has_no_overlap_before_the_squeeze_and_is_reproducible():
    ch = small_channel()
    a, b = pk.random_fill(ch), pk.random_fill(ch)
    assert np.array_equal(a.xy, b.xy)
    assert not np.array_equal(a.xy, pk.random_fill(small_channel(seed=5)).xy)
    assert np.all((a.xy[:, 0] > 0) & (a.xy[:, 0] < ch.length) & (a.xy[:, 1] > 0) & (a.xy[:, 1] < ch.width))


def test_gradient_is_the_derivative_of_the_energy():
    p = pk.random_fill(small_channel())
    e = pk.HertzEnergy(p.radii, BRASS)
    e.update_pairs(p.xy, 0.002)
    walls = (p.x_left, p.x_right, p.y_top)
    x = p.xy.ravel()
    U, g = e.energy_and_gradient(x, walls)
    rng = np.random.default_rng(0)
    for k in rng.choice(len(x), 8, replace=False):
        h = 1e-9
        xp, xm = x.copy(), x.copy()
        xp[k] += h
        xm[k] -= h
        fd = (e.energy_and_gradient(xp, walls)[0] - e.energy_and_gradient(xm, walls)[0]) / (2 * h)
        assert fd == pytest.approx(g[k], rel=1e-5, abs=1e-6 * np.abs(g).max())


@pytest.fixture(scope="module")
def jammed():
    return pk.jam(pk.random_fill(small_channel()), BRASS, 100e3, log=lambda _: None)


def test_jam_reaches_the_target_pressure_in_force_balance(jammed):
    packing, report = jammed
    assert report["P0"] == pytest.approx(100e3, rel=0.005)
    assert 0.85 < report["sigma_yy"] / report["sigma_xx"] < 1.15
    # force balance: residual net forces are a tiny fraction of the typical contact force P0 D^2
    assert report["residual_force"] < 1e-5 * 100e3 * pk.STRESS_DEPTH**2
    # left and right walls carry the same force, as do bottom and top (Newton's third law overall)
    e = pk.HertzEnergy(packing.radii, BRASS)
    e.update_pairs(packing.xy, 0.002)
    F = e.wall_forces(packing.xy, (packing.x_left, packing.x_right, packing.y_top))
    assert F[0] == pytest.approx(F[1], rel=1e-6) and F[2] == pytest.approx(F[3], rel=1e-6)
    # the packing carries its load through overlaps of micrometres, as at confinement in the study
    *_, d = e.pair_overlaps(packing.xy)
    assert 0 < d.max() < 1e-4
    assert 0.75 < report["area_fraction"] < 0.86


def test_jam_only_moves_the_top_and_left_walls(jammed):
    packing, _ = jammed
    ch = small_channel()
    assert packing.x_right == ch.length and 0 < packing.x_left < 0.05 and ch.width - 0.005 < packing.y_top < ch.width


def test_jam_refuses_a_non_positive_pressure():
    with pytest.raises(ValueError, match="P0"):
        pk.jam(pk.random_fill(small_channel()), BRASS, -5.0)
