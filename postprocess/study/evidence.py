"""A campaign's numbers as the findings' rules read them: Evidence (the ensemble's points, the runs,
the states) and Measured (a mean with its standard error).

    settings(summary)                        -> [(setting, its runs)]: one per value of the swept settings
    Evidence(ensemble, summary, states_dir)  -> the numbers of one setting, by grid point

A campaign that sweeps a setting of its runs (the jamming method, dt, the recording interval, free
rotations, the channel's width or length) has several ensemble points at one (law, P0, u_p): they
are judged setting by setting, never mixed. Missing is raised where the campaign really lacks the
runs, pressures, columns or errors a rule needs: the one exception the scorecard reads as "cannot
test".
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from postprocess.campaign.ensemble import SETTINGS, sem, usable_mask, with_point_columns
from postprocess.campaign import speed_laws
from postprocess.campaign.powerlaw import PowerLaw

#: A grid point of the study: a law, a target pressure and a piston speed.
POINT = ["law", "P0_target", "u_p"]
#: The settings a campaign may sweep at one grid point, with their units (ensemble.SETTINGS and the
#: jamming method): each value is judged on its own.
SETTING_UNITS = {"jam": "", "dt": "s", "dt_safety": "", "record_interval": "s", "free_rotations": "",
                 "width": "m", "length": "m"}
assert set(SETTING_UNITS) <= SETTINGS | {"jam"}


class Missing(Exception):
    """The campaign cannot test this: the message says what it lacks."""


class AmbiguousCampaign(ValueError):
    """Several points at one (law, P0, u_p) that no settings column tells apart."""


@dataclass(frozen=True)
class Measured:
    """An ensemble mean with its standard error and member count. With one member there is no
    seed-to-seed error: a front speed then carries its fit's standard error (fit_error), any other
    quantity none (NaN)."""
    mean: float
    sem: float
    n: int
    fit_error: bool = False

    @property
    def err(self) -> float:
        return self.sem if np.isfinite(self.sem) else 0.0

    def __str__(self):
        if not np.isfinite(self.mean):
            return "-"
        spread = f" ± {self.sem:.2g}" if np.isfinite(self.sem) else ""
        return f"{self.mean:.3g}{spread} (n={self.n}{', fit error' if self.fit_error else ''})"


def ratio(a: Measured, b: Measured) -> Measured:
    """a / b with the sems propagated (independent)."""
    r = a.mean / b.mean
    rel = math.hypot(a.sem / a.mean if np.isfinite(a.sem) else 0.0, b.sem / b.mean if np.isfinite(b.sem) else 0.0)
    has_sem = np.isfinite(a.sem) or np.isfinite(b.sem)
    return Measured(r, abs(r) * rel if has_sem else math.nan, min(a.n, b.n), a.fit_error or b.fit_error)


def over_states(values: pd.Series) -> Measured:
    """The mean of values with its standard error (NaN with fewer than two)."""
    values = values.astype(float).dropna()
    n = len(values)
    return Measured(float(values.mean()) if n else math.nan, sem(values), n)


def kpa(P0: float) -> str:
    return f"{P0 / 1e3:g} kPa"


def listing(values: dict[float, Measured]) -> str:
    return "; ".join(f"{kpa(P0)}: {m}" for P0, m in values.items())


def fitted(fit: PowerLaw, what: str) -> PowerLaw:
    """The fit, or Missing when it has no error to judge by."""
    if not (np.isfinite(fit.exponent) and np.isfinite(fit.stderr)):
        raise Missing(f"the fit of {what} has {fit.points} points and no error (one packing needs three pressures)")
    return fit


# --- the settings a campaign sweeps ---------------------------------------------------------------

def swept(summary: pd.DataFrame) -> list[str]:
    """The settings columns that take more than one value at some grid point (a dt chosen by the
    band of u_p is not swept: it has one value at each point)."""
    table = with_point_columns(summary)
    columns = [c for c in SETTING_UNITS if c in table]
    return [c for c in columns if (table.groupby(POINT)[c].nunique(dropna=False) > 1).any()]


def setting_label(setting: dict) -> str:
    """'dt = 1e-07 s, width = 0.4 m' ('' for a campaign that sweeps nothing)."""
    def one(name, value):
        shown = f"{value:g}" if isinstance(value, float) else str(value)
        return f"{name} = {shown} {SETTING_UNITS[name]}".rstrip()
    return ", ".join(one(name, value) for name, value in setting.items())


def settings(summary: pd.DataFrame) -> list[tuple[dict, pd.DataFrame]]:
    """The campaign's runs by value of its swept settings: [(setting, runs)], one ({}, summary)
    when it sweeps none."""
    columns = swept(summary)
    if not columns:
        return [({}, summary)]
    groups = summary.groupby(columns[0] if len(columns) == 1 else columns, sort=True, dropna=False)
    return [(dict(zip(columns, key if isinstance(key, tuple) else (key,))), runs) for key, runs in groups]


def one_point_each(ens: pd.DataFrame) -> pd.DataFrame:
    """The ensemble, refused when two of its points share a (law, P0, u_p)."""
    twins = ens[ens.duplicated(POINT, keep=False)]
    if not twins.empty:
        points = ", ".join(twins["point"].astype(str)[:2]) if "point" in twins else "?"
        raise AmbiguousCampaign(f"findings: points {points} share law, P0 and u_p, and no settings column "
                                f"({', '.join(SETTING_UNITS)}) tells them apart: judge them as separate campaigns")
    return ens


# --- the evidence of one setting ------------------------------------------------------------------

class Evidence:
    """One setting's numbers by grid point: the ensemble (means over packings, one point per law,
    P0 and u_p), the per-run summary and, optionally, the states' networks. across=True: the whole
    campaign, for the rules that compare its settings (its points are not one per grid point)."""

    def __init__(self, ensemble: pd.DataFrame, summary: pd.DataFrame, states_dir=None, across: bool = False):
        self.ens = (ensemble if across else one_point_each(ensemble)).sort_values(["law", "u_p", "P0_target"])
        self.summary = with_point_columns(summary)  # `point` ties a run to its ensemble point
        self.usable = self.summary[usable_mask(self.summary)]
        self.states_dir = Path(states_dir) if states_dir is not None else None

    def speeds(self, law: str) -> list[float]:
        return sorted(self.ens.loc[self.ens["law"] == law, "u_p"].astype(float).unique())

    def weakest(self, law: str) -> float:
        speeds = self.speeds(law)
        if not speeds:
            raise Missing(f"no {law} runs")
        return speeds[0]

    def at(self, law: str, u_p: float, quantity: str) -> pd.DataFrame:
        """The points of law at u_p (by P0) that measured quantity; Missing if none."""
        rows = self.ens[(self.ens["law"] == law) & np.isclose(self.ens["u_p"].astype(float), u_p)]
        if rows.empty:
            raise Missing(f"no {law} runs at u_p = {u_p:g} m/s")
        name = f"{quantity}_mean"
        if name not in rows or not np.isfinite(rows[name].astype(float)).any():
            raise Missing(f"no {law} run at u_p = {u_p:g} m/s measured {quantity}")
        return rows[np.isfinite(rows[name].astype(float))].sort_values("P0_target")

    @staticmethod
    def value(row, quantity: str) -> Measured:
        n = row.get(f"{quantity}_n", 1)
        mean, sem = float(row[f"{quantity}_mean"]), float(row.get(f"{quantity}_sem", math.nan))
        # one packing: a front speed's own fit error (v_s_err, v_front_err@X) is the only error known
        fit = (quantity.replace("@", "_err@") if "@" in quantity else f"{quantity}_err") + "_mean"
        if not np.isfinite(sem) and np.isfinite(row.get(fit, math.nan)):
            return Measured(mean, float(row[fit]), int(n) if np.isfinite(n) else 0, fit_error=True)
        return Measured(mean, sem, int(n) if np.isfinite(n) else 0)

    def per_pressure(self, law: str, u_p: float, quantity: str) -> dict[float, Measured]:
        return {float(r["P0_target"]): self.value(r, quantity) for _, r in self.at(law, u_p, quantity).iterrows()}

    def p0_fit(self, law: str, u_p: float, quantity: str) -> PowerLaw:
        return self.fit_over(self.at(law, u_p, quantity), "P0", quantity, f"{law} {quantity} over P0 at {u_p:g} m/s")

    def runs_of(self, points: pd.DataFrame) -> pd.DataFrame | None:
        """The usable runs of the ensemble's points, by packing (`seed`); None when the summary or
        the points cannot say which runs those are (speed_laws.members, the fits' own rule)."""
        return speed_laws.members(points, self.usable)

    def fit_over(self, points: pd.DataFrame, x: str, quantity: str, what: str) -> PowerLaw:
        """quantity ~ x^b over the ensemble's points (x: "P0" or "u_p"), by the one rule every
        report follows (speed_laws.fit_over: paired over the packings measured at every point when
        two are, else fitted to the points' means)."""
        return fitted(speed_laws.fit_over(points, self.usable, x, quantity), what)

    def paired_ratio(self, a: tuple[str, float, str], b: tuple[str, float, str], P0: float) -> Measured:
        """a / b at P0, a and b each (law, u_p, quantity): the mean over packings of each packing's
        own ratio, with its standard error, when two packings measured both (a Brake state starts
        from the elastic state of its packing, one state serves every u_p: a and b share each
        packing's offset, which a ratio of means would count twice); else the ratio of the means,
        their errors taken as independent."""
        points = [self.at(law, u_p, q) for law, u_p, q in (a, b)]
        points = [rows[np.isclose(rows["P0_target"].astype(float), P0)] for rows in points]
        if any(rows.empty for rows in points):
            raise Missing(f"no point at {kpa(P0)} for {a} or {b}")
        each = self.per_packing_ratios(points, a[2], b[2])
        if each is not None:
            return Measured(float(each.mean()), sem(each), len(each))
        return ratio(self.value(points[0].iloc[0], a[2]), self.value(points[1].iloc[0], b[2]))

    def per_packing_ratios(self, points: list[pd.DataFrame], qa: str, qb: str) -> pd.Series | None:
        """Each packing's qa / qb over the two points' runs, None unless two packings measured both."""
        runs = [self.runs_of(rows) for rows in points]
        if any(r is None or q not in r for r, q in zip(runs, (qa, qb))):
            return None
        top, bottom = runs[0].set_index("seed")[qa], runs[1].set_index("seed")[qb]
        if not (top.index.is_unique and bottom.index.is_unique):
            return None
        each = (top / bottom).dropna()
        each = each[np.isfinite(each)]
        return each if len(each) >= 2 else None

    def states(self, law: str | None = None) -> pd.DataFrame:
        """One summary row per jammed state."""
        rows = self.summary if law is None else self.summary[self.summary["law"] == law]
        if "state" not in rows or rows.empty:
            raise Missing(f"no {law + ' ' if law else ''}states in the summary")
        return rows.drop_duplicates("state")

    def state_column(self, law: str | None, column: str) -> pd.DataFrame:
        """The states (of law) with a finite column; Missing when none has it."""
        states = self.states(law)
        if column not in states or not np.isfinite(states[column].astype(float)).any():
            raise Missing(f"no {law + ' ' if law else ''}state in the summary has {column}")
        return states[np.isfinite(states[column].astype(float))]

    def network(self, state: str) -> dict | None:
        """The state's contact network (network.npz), None without states_dir or the file."""
        path = self.states_dir / state / "network.npz" if self.states_dir is not None else None
        return dict(np.load(path)) if path is not None and path.exists() else None
