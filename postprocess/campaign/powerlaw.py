"""Power-law fits y = A x^b with the exponent's uncertainty (the P0^(1/6) and u_p^(1/5) scalings).

A fit is weighted when every point has a finite, positive error (the seed-to-seed standard error
of an ensemble mean): the exponent's error is then the weighted least-squares one, scaled up by the
Birge ratio sqrt(chi^2 / dof) when the points scatter more than their errors say (never down). With
one packing per point there are no errors: the fit is unweighted and its error comes from the
residuals, which needs three points at least.

When every packing is measured at every x (paired_power_law_fit), the exponent is fitted within
each packing and averaged over them, its error the standard error of that mean. The points of an
ensemble are not independent: one packing serves every u_p, and a hydrostatic fill keeps its
network across P0 (its deviation from the ensemble's mean v_s correlates across P0 at 0.67-0.97 in
the paper campaign), so a packing's offset, common to its points, shifts no exponent of its own,
while a fit to the ensemble's means counts it as independent scatter at every point.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from postprocess.campaign.ensemble import sem


@dataclass(frozen=True)
class PowerLaw:
    exponent: float
    stderr: float  # NaN when the points cannot say (two points without errors)
    points: int
    weighted: bool
    packings: int = 0  # > 0: paired, the mean of as many packings' own exponents

    def __str__(self):
        err = f" ± {self.stderr:.3f}" if np.isfinite(self.stderr) else ""
        how = (f"paired over {self.packings} packings" if self.packings else
               "weighted" if self.weighted else "unweighted")
        return f"{self.exponent:.3f}{err} ({self.points} points, {how})"


def power_law_fit(x, y, y_err=None) -> PowerLaw:
    """Fit log y = log A + b log x over the points with finite, positive x and y (and y_err, when
    weighted). y_err is the absolute error of y (its log error is y_err / y)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    err = np.full_like(y, np.nan) if y_err is None else np.asarray(y_err, float)
    use = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
    weighted = bool(use.sum() >= 2 and np.all(np.isfinite(err[use]) & (err[use] > 0)))
    if use.sum() < 2 or np.ptp(np.log(x[use])) == 0:
        return PowerLaw(np.nan, np.nan, int(use.sum()), weighted)
    lx, ly = np.log(x[use]), np.log(y[use])
    sigma = err[use] / y[use] if weighted else np.ones_like(ly)
    A = np.column_stack([np.ones_like(lx), lx])
    w = 1.0 / sigma**2
    cov = np.linalg.inv(A.T @ (A * w[:, None]))
    coef = cov @ (A.T @ (w * ly))
    dof = len(ly) - 2
    chi2 = float(np.sum(w * (ly - A @ coef) ** 2))
    if weighted:
        scale = max(1.0, chi2 / dof) if dof > 0 else 1.0
    else:
        scale = chi2 / dof if dof > 0 else np.nan  # residual variance (sigma = 1)
    return PowerLaw(float(coef[1]), float(np.sqrt(cov[1, 1] * scale)), int(use.sum()), weighted)


def paired_power_law_fit(x, y, packing, grid=None) -> PowerLaw:
    """The exponent b of y = A_k x^b, A_k each packing's own: fitted (unweighted, log-log) within
    each packing k that has a finite, positive y at every grid value of the fit (grid: the points'
    nominal x, such as P0_target where x is the P0 each state reached; x itself by default), then
    averaged over those packings, the error their standard error (ddof = 1). NaN with fewer than
    two such packings."""
    frame = pd.DataFrame({"x": np.asarray(x, float), "y": np.asarray(y, float), "k": np.asarray(packing),
                          "grid": np.asarray(x if grid is None else grid, float)})
    frame = frame[np.isfinite(frame.x) & (frame.x > 0)]
    nominal = np.unique(frame.grid)
    exponents = []
    for _, rows in frame.groupby("k"):
        complete = len(rows) == len(nominal) and np.array_equal(np.sort(rows.grid.to_numpy()), nominal)
        if len(nominal) >= 2 and complete and np.all(np.isfinite(rows.y) & (rows.y > 0)):
            exponents.append(np.polyfit(np.log(rows.x), np.log(rows.y), 1)[0])
    n = len(exponents)
    if n < 2:
        return PowerLaw(np.nan, np.nan, n * len(nominal), False, n)
    return PowerLaw(float(np.mean(exponents)), sem(exponents),
                    n * len(nominal), False, n)
