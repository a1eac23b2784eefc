"""Energies of a run on synthetic series with closed forms."""

import numpy as np
import pytest

from postprocess.analysis import dissipation_ratio, piston_work, thresholds


def test_piston_work_of_a_linearly_rising_force_is_the_closed_form():
    t = np.linspace(0.0, 2e-3, 41)
    a, u_p = 3e8, 10.0  # F = a t
    W = piston_work(t, a * t, u_p)
    assert np.allclose(W, a * u_p * t**2 / 2, rtol=1e-12, atol=0)


def test_piston_work_of_a_constant_force_and_the_dissipation_ratio():
    t = np.linspace(0.0, 1e-3, 11)
    W = piston_work(t, np.full_like(t, 1600.0), 70.0)
    assert W[-1] == pytest.approx(1600.0 * 70.0 * 1e-3, rel=1e-12)
    E_p = 0.45 * W  # a run that dissipates 45% of the work
    assert dissipation_ratio(E_p, W) == pytest.approx(0.45, rel=1e-12)
    assert np.isnan(dissipation_ratio(np.zeros(3), np.zeros(3)))


def test_thresholds_of_the_study():
    assert thresholds(70.0) == pytest.approx([0.005, 0.05, 0.5, 5.0, 35.0])
    assert thresholds(0.8) == pytest.approx([0.005, 0.05, 0.4])
