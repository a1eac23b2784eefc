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


def compiled_energy(p, walls, skin=0.002):
    from yade_scripts import minimiser
    R = p.radii
    pairs = minimiser.candidate_pairs(p.xy, R, skin, walls[0], walls[2])
    k = minimiser.pair_stiffness(pairs, R, BRASS.E_star)
    grad, wall_force = np.empty_like(p.xy), np.empty(4)
    U = minimiser.energy(p.xy, R, pairs, k, 4 / 3 * BRASS.E_star * np.sqrt(R), *walls, grad, wall_force)
    return U, grad, wall_force, pairs


def test_compiled_energy_is_numpys_energy():
    """Two implementations of the same Hertz energy (numpy's, the reference; numba's, the
    minimiser's) agree on a squeezed fill full of overlaps: energy, gradient, wall forces, pairs."""
    p = pk.random_fill(small_channel())
    walls = (p.x_left, p.x_right, p.y_top)
    e = pk.HertzEnergy(p.radii, BRASS)
    e.update_pairs(p.xy, 0.002)
    U_ref, g_ref = e.energy_and_gradient(p.xy.ravel(), walls)
    U, g, F, pairs = compiled_energy(p, walls)
    assert U_ref > 0 and U == pytest.approx(U_ref, rel=1e-12)
    np.testing.assert_allclose(g.ravel(), g_ref, rtol=1e-9, atol=1e-9 * np.abs(g_ref).max())
    np.testing.assert_allclose(F, e.wall_forces(p.xy, walls), rtol=1e-12)
    assert {tuple(q) for q in pairs} == {tuple(q) for q in e.pairs}


def test_enthalpy_gradient_is_its_derivative_box_included():
    """dH/dz by finite differences, the two wall coordinates (L, W) included: the chain rule
    through the box frame is what makes each wall pair carry P0 at the minimum."""
    from yade_scripts import minimiser
    p = pk.random_fill(small_channel()).scaled(0.995)
    R, n, P_box = p.radii, len(p.radii), 100e3
    L0, W0 = p.length, p.y_top
    frame = np.array([p.x_right, L0, W0, pk.Channel().stress_depth])
    rng = np.random.default_rng(1)
    z = np.empty(2 * n + 2)
    z[0::2][:n], z[1::2][:n] = p.x_right - p.xy[:, 0], p.xy[:, 1]
    z[2 * n:] = L0 * 0.999, W0 * 1.001  # a box away from the frame's reference
    pairs = minimiser.candidate_pairs(p.xy, R, 0.005, p.x_left, p.y_top)
    k = minimiser.pair_stiffness(pairs, R, BRASS.E_star)
    k_wall = 4 / 3 * BRASS.E_star * np.sqrt(R)

    def H(zz):
        g, xy, F = np.empty(2 * n + 2), np.empty((n, 2)), np.empty(4)
        return minimiser.enthalpy(zz, xy, R, pairs, k, k_wall, frame, P_box, g, F, np.empty((n, 2))), g

    _, g = H(z)
    for i in [*rng.choice(2 * n, 6, replace=False), 2 * n, 2 * n + 1]:
        h = 1e-9
        zp, zm = z.copy(), z.copy()
        zp[i] += h
        zm[i] -= h
        fd = (H(zp)[0] - H(zm)[0]) / (2 * h)
        assert fd == pytest.approx(g[i], rel=1e-5, abs=1e-6 * np.abs(g).max()), i


def brute_force_pairs(xy, radii, skin):
    """Every pair (i < j) closer than R_i + R_j + skin, by looking at all n (n - 1) / 2 of them."""
    i, j = np.triu_indices(len(radii), 1)
    close = np.hypot(*(xy[j] - xy[i]).T) < radii[i] + radii[j] + skin
    return {(int(a), int(b)) for a, b in zip(i[close], j[close])}


@pytest.mark.parametrize("x_left", [0.0, 0.03])
def test_cell_list_finds_exactly_the_pairs_of_a_brute_force_search(x_left):
    """The minimiser's cell list against all pairs, on a random fill squeezed into a box whose left
    wall has moved in (the frame of a jam under way), a skin as the minimiser's and a wider one;
    each pair once, as i < j, in ascending i."""
    from yade_scripts import minimiser
    p = pk.random_fill(small_channel(seed=7)).scaled(0.96)
    p.xy[:, 0] += x_left - p.x_left  # the box no longer starts at x = 0
    for skin in (0.2 * p.radii.min(), 3 * p.radii.max()):
        pairs = minimiser.candidate_pairs(p.xy, p.radii, skin, x_left, p.y_top)
        assert np.all(pairs[:, 0] < pairs[:, 1]) and np.all(np.diff(pairs[:, 0]) >= 0)
        found = {(int(a), int(b)) for a, b in pairs}
        assert len(found) == len(pairs) and found == brute_force_pairs(p.xy, p.radii, skin)


def assert_force_balance(packing, P0):
    """The net force on every granule and on the two free walls (the wall's push P0 W D against the
    granules' force on it, the granules carried with the box), recomputed by numpy's energy (its own
    neighbour search, cKDTree): at most the jam's force tolerance (the minimiser's stopping rule,
    checked from outside)."""
    tol = pk.FORCE_TOLERANCE * P0 * packing.depth**2
    e = pk.HertzEnergy(packing.radii, BRASS)
    e.update_pairs(packing.xy, 0.2 * packing.radii.min())
    walls = (packing.x_left, packing.x_right, packing.y_top)
    _, grad = e.energy_and_gradient(packing.xy.ravel(), walls)
    g = grad.reshape(-1, 2)
    assert np.abs(g).max() <= tol
    F = e.wall_forces(packing.xy, walls)
    L, W, D = packing.length, packing.y_top, packing.depth
    carried_x = -np.sum(g[:, 0] * (packing.x_right - packing.xy[:, 0])) / L  # dU/dL, granules in the box's frame
    carried_y = np.sum(g[:, 1] * packing.xy[:, 1]) / W
    assert abs(carried_x - F[0] + P0 * W * D) <= tol
    assert abs(carried_y - F[3] + P0 * L * D) <= tol
    # and so each wall pair carries P0 to a few parts in 1e7
    assert F[0] / (W * D) == pytest.approx(P0, rel=1e-6) and F[3] / (L * D) == pytest.approx(P0, rel=1e-6)


def test_jammed_state_is_in_force_balance_by_an_independent_energy(jammed):
    assert_force_balance(jammed[0], 100e3)


@pytest.fixture(scope="module")
def jammed():
    return pk.jam(pk.random_fill(small_channel()), BRASS, 100e3, log=lambda _: None)


def test_jam_reaches_the_target_pressure_in_force_balance(jammed):
    packing, report = jammed
    assert report["method"] == "hydrostatic"
    # each wall pair carries P0 on its own (the 0.98-1.02 stress ratio, and better)
    assert report["sigma_xx"] == pytest.approx(100e3, rel=0.005)
    assert report["sigma_yy"] == pytest.approx(100e3, rel=0.005)
    # force balance: residual net forces are a tiny fraction of the typical contact force P0 D^2
    assert report["residual_force"] <= 1e-7 * 100e3 * pk.Channel().stress_depth**2
    # left and right walls carry the same force, as do bottom and top (Newton's third law overall)
    e = pk.HertzEnergy(packing.radii, BRASS)
    e.update_pairs(packing.xy, 0.002)
    F = e.wall_forces(packing.xy, (packing.x_left, packing.x_right, packing.y_top))
    assert F[0] == pytest.approx(F[1], rel=1e-6) and F[2] == pytest.approx(F[3], rel=1e-6)
    # the packing carries its load through overlaps of micrometres, as at confinement in the study
    *_, d = e.pair_overlaps(packing.xy)
    assert 0 < d.max() < 1e-4
    assert 0.75 < report["area_fraction"] < 0.86


def test_the_same_fill_jams_to_the_same_state_bit_for_bit(jammed):
    again, _ = pk.jam(pk.random_fill(small_channel()), BRASS, 100e3, log=lambda _: None)
    assert np.array_equal(again.xy, jammed[0].xy) and again.x_left == jammed[0].x_left


def test_a_stored_path_through_jamming_gives_every_P0_the_state_of_a_whole_jam(jammed):
    """The path through jamming is computed once for a fill and shared by its P0s: a jam from the
    stored path is the whole jam, bit for bit, work counted included."""
    store, computed = {}, []

    def through(compute):
        if "path" not in store:
            computed.append(1)
            store["path"] = compute()
        jammed_path, residual, evals = store["path"]
        return pk.Packing(jammed_path.xy.copy(), jammed_path.radii, jammed_path.x_left, jammed_path.x_right,
                          jammed_path.y_top), residual, evals
    for P0 in (212e3, 100e3):
        alone, report = pk.jam(pk.random_fill(small_channel()), BRASS, P0, log=lambda _: None)
        shared, shared_report = pk.jam(pk.random_fill(small_channel()), BRASS, P0, log=lambda _: None, through=through)
        assert np.array_equal(shared.xy, alone.xy) and (shared.x_left, shared.y_top) == (alone.x_left, alone.y_top)
        assert shared_report == report
    assert computed == [1]
    assert np.array_equal(shared.xy, jammed[0].xy)


def test_segmented_jam_of_one_piece_is_the_hydrostatic_state_bit_for_bit(jammed):
    """A channel of fewer than 1.5 SEGMENT_GRANULES (the study's) is one piece: today's state."""
    again, report = pk.jam(pk.random_fill(small_channel()), BRASS, 100e3, log=lambda _: None, method="segmented")
    assert np.array_equal(again.xy, jammed[0].xy) and again.x_left == jammed[0].x_left
    assert again.y_top == jammed[0].y_top and "segments" not in report


def test_segmented_jam_of_three_pieces_reaches_P0_in_force_balance(monkeypatch):
    """Cut into three pieces, jammed apart, put end to end and relaxed whole: each wall pair at P0,
    every granule kept in its place in the arrays, inside the box, in force balance."""
    monkeypatch.setattr(pk, "SEGMENT_GRANULES", 100)
    fill = pk.random_fill(small_channel())
    radii = fill.radii.copy()
    packing, report = pk.jam(fill, BRASS, 100e3, log=lambda _: None, method="segmented")
    assert report["segments"] == 3 and report["minimisations"] == 3 * 3 + 1
    assert report["sigma_xx"] == pytest.approx(100e3, rel=0.005) and report["sigma_yy"] == pytest.approx(100e3, rel=0.005)
    assert np.array_equal(packing.radii, radii) and packing.x_right == small_channel().length
    inside = (packing.xy[:, 0] > packing.x_left) & (packing.xy[:, 0] < packing.x_right)
    assert inside.all() and (packing.xy[:, 1] > 0).all() and (packing.xy[:, 1] < packing.y_top).all()
    assert_force_balance(packing, 100e3)


def test_jam_only_moves_the_top_and_left_walls_and_compresses(jammed):
    packing, _ = jammed
    ch = small_channel()
    assert packing.x_right == ch.length and packing.xy[:, 1].min() > 0
    # each wall pair goes where its stress is P0: mostly inward, one of them may give a little
    assert abs(packing.x_left) < 0.02 and abs(packing.y_top - ch.width) < 0.02
    assert packing.length * packing.y_top < ch.length * ch.width


def test_the_isotropic_method_of_earlier_states_still_reaches_P0():
    packing, report = pk.jam(pk.random_fill(small_channel()), BRASS, 100e3, log=lambda _: None, method="isotropic")
    assert report["P0"] == pytest.approx(100e3, rel=0.005) and report["method"] == "isotropic"
    # one strain for both wall pairs: the stress ratio is whatever the packing gives
    assert report["sigma_yy"] / report["sigma_xx"] != pytest.approx(1.0, abs=0.005)
    # the left wall moved by the same fraction of the length as the top wall of the width
    ch = small_channel()
    assert 1 - packing.length / ch.length == pytest.approx(1 - packing.y_top / ch.width, rel=1e-9)


def test_jam_refuses_a_non_positive_pressure_and_an_unknown_method():
    with pytest.raises(ValueError, match="P0"):
        pk.jam(pk.random_fill(small_channel()), BRASS, -5.0)
    with pytest.raises(ValueError, match="jamming method"):
        pk.jam(pk.random_fill(small_channel()), BRASS, 1e5, method="fire")
