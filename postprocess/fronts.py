"""Front profiles, x-t curves and front speeds (SPEC section 4).

A profile is the mean v_x of the granules in each of 80 uniform bins along x, with a cubic spline
through the bin means. For a velocity threshold, the front is the farthest x from the piston where
the profile reaches the threshold; a straight-line fit of that position against time is the
threshold's front speed. The front speed v_s is that of the lowest threshold.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

N_BINS = 80


def profile(x, vx, x_min, x_max, bins=N_BINS):
    """(bin centres, mean v_x per bin); empty bins are NaN."""
    edges = np.linspace(x_min, x_max, bins + 1)
    index = np.clip(np.digitize(x, edges) - 1, 0, bins - 1)
    count = np.bincount(index, minlength=bins)
    total = np.bincount(index, weights=vx, minlength=bins)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(count > 0, total / np.maximum(count, 1), np.nan)
    return 0.5 * (edges[1:] + edges[:-1]), mean


def front_position(centres, mean_vx, threshold, resolution=20):
    """Largest x where the spline through the bin means reaches `threshold` (NaN if nowhere)."""
    ok = np.isfinite(mean_vx)
    if ok.sum() < 4:
        return np.nan
    spline = CubicSpline(centres[ok], mean_vx[ok])
    fine = np.linspace(centres[ok][0], centres[ok][-1], resolution * ok.sum())
    above = np.flatnonzero(spline(fine) >= threshold)
    return float(fine[above[-1]]) if len(above) else np.nan


def front_curves(t, x_frames, vx_frames, x_min, x_max, thresholds, bins=N_BINS):
    """x-t curves: array (len(t), len(thresholds)) of front positions."""
    out = np.full((len(t), len(thresholds)), np.nan)
    for k, (x, vx) in enumerate(zip(x_frames, vx_frames)):
        centres, mean = profile(x, vx, x_min, x_max, bins)
        for j, threshold in enumerate(thresholds):
            out[k, j] = front_position(centres, mean, threshold)
    return out


@dataclass(frozen=True)
class FrontSpeed:
    speed: float  # m/s
    stderr: float  # m/s, standard error of the slope
    t_start: float  # s, the fit window
    t_end: float
    points: int


def front_speed(t, x_front, x_from, x_to):
    """Least-squares slope of x_front(t) over the samples with x_from <= x_front <= x_to (the
    window keeps out the start-up near the piston and the arrival at the far end)."""
    t, x_front = np.asarray(t, float), np.asarray(x_front, float)
    use = np.isfinite(x_front) & (x_front >= x_from) & (x_front <= x_to)
    if use.sum() < 3:
        return FrontSpeed(np.nan, np.nan, np.nan, np.nan, int(use.sum()))
    (slope, intercept), cov = np.polyfit(t[use], x_front[use], 1, cov=True)
    return FrontSpeed(float(slope), float(np.sqrt(cov[0, 0])), float(t[use][0]), float(t[use][-1]),
                      int(use.sum()))
