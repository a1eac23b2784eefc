"""Front analysis on synthetic shocks of known speed (SPEC section 4)."""

import numpy as np
import pytest

from postprocess.fronts import front_curves, front_speed, profile


def synthetic_run(v_s=250.0, u_p=10.0, n=2000, length=4.0, noise=0.02, precursor=None, seed=0):
    """Granules at random x; v_x a smoothed step of height u_p moving at v_s, plus noise. With a
    precursor (speed, height) a faster, weaker step runs ahead."""
    rng = np.random.default_rng(seed)
    x = np.sort(rng.uniform(0, length, n))
    t = np.linspace(1e-3, 12e-3, 45)
    width = 0.05
    frames = []
    for ti in t:
        v = u_p / (1 + np.exp((x - v_s * ti) / width))
        if precursor:
            c, h = precursor
            v += h / (1 + np.exp((x - c * ti) / width))
        frames.append(v + noise * u_p * rng.standard_normal(n) * 0.01)
    return t, np.tile(x, (len(t), 1)), np.array(frames)


def test_profile_bins_average_velocity():
    centres, mean = profile(np.array([0.1, 0.2, 3.9]), np.array([1.0, 3.0, 5.0]), 0.0, 4.0, bins=4)
    assert np.allclose(centres, [0.5, 1.5, 2.5, 3.5])
    assert mean[0] == 2.0 and mean[3] == 5.0 and np.isnan(mean[1])


@pytest.mark.parametrize("v_s", [150.0, 250.0, 400.0])
def test_front_speed_of_a_moving_step_is_recovered_within_1_percent(v_s):
    t, x, vx = synthetic_run(v_s=v_s)
    curves = front_curves(t, x, vx, 0.0, 4.0, [0.5, 5.0])
    for j in range(2):
        fit = front_speed(t, curves[:, j], 0.3, 3.7)
        assert fit.speed == pytest.approx(v_s, rel=0.01)
        assert fit.points >= 5 and fit.stderr < 0.01 * v_s


def test_thresholds_of_a_precursor_are_ordered():
    """A weak fast precursor ahead of the main front: low thresholds see the precursor's speed."""
    t, x, vx = synthetic_run(v_s=200.0, precursor=(320.0, 0.5))
    curves = front_curves(t, x, vx, 0.0, 4.0, [0.05, 0.3, 2.0, 5.0])
    speeds = [front_speed(t, curves[:, j], 0.3, 3.7).speed for j in range(4)]
    assert speeds[0] == pytest.approx(320.0, rel=0.02)
    assert speeds[-1] == pytest.approx(200.0, rel=0.02)
    assert all(a >= b - 1e-6 for a, b in zip(speeds, speeds[1:]))
    # at every time the lower threshold lies ahead
    ok = np.all(np.isfinite(curves), axis=1)
    assert np.all(np.diff(curves[ok], axis=1) <= 1e-9)
