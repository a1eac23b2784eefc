"""A campaign's seeds as ensembles of packings: per-run rows -> one row per grid point.

    ensemble(summary) -> one row per GROUP_KEYS value: for every measured numeric quantity q,
    q_mean, q_std (ddof=1), q_sem (= std / sqrt(n)) and q_n (its finite members); beside them
    n_members (rows of the group), n_usable (rows whose status gives numbers), n_asked (seeds the
    campaign asks for at that point) and incomplete (n_usable < n_asked).

A member that is unusable (rules.UNUSABLE) is an empty row of the summary: it is counted in
n_members and n_asked, never averaged. A usable member that measured no number for q (a front that
made no speed, say) lowers q_n only; the figures and the report print n beside each mean.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pandas as pd

from protocol.rules import UNUSABLE

#: The jamming method of a state whose row does not say (protocol.params.JAM_METHODS[0], the default).
DEFAULT_JAM = "hydrostatic"
#: The columns that make a grid point: law, target pressure, piston speed, jamming method, and
#: `point`, the run key without its seed (every other parameter: dt, recording interval, channel,
#: options), so that a campaign sweeping dt or the channel never averages different settings.
GROUP_KEYS = ["law", "P0_target", "u_p", "jam", "point"]

#: Numeric columns that are settings of a run or of its analysis, not measurements: not averaged.
SETTINGS = {"seed", "dt", "dt_safety", "record_interval", "free_rotations", "width", "length", "v_threshold",
            "fit_x_from", "fit_x_to", "n_asked"}
#: The suffixes of each quantity's statistics.
STATISTICS = ("mean", "std", "sem", "n")

_SEED = re.compile(r"~seed=[^~]*")


def point_of(key: str) -> str:
    """A run key without its seed: the runs of one grid point over the packings of an ensemble."""
    return _SEED.sub("", str(key))


def with_point_columns(summary: pd.DataFrame) -> pd.DataFrame:
    """The summary with `jam` and `point` present (a summary made before they existed, or a
    synthetic one, gets the default method and its key without the seed)."""
    table = summary.copy()
    if "jam" not in table:
        table["jam"] = table["method"] if "method" in table else DEFAULT_JAM
    table["jam"] = table["jam"].fillna(DEFAULT_JAM)
    if "point" not in table:
        table["point"] = table["key"].map(point_of) if "key" in table else ""
    return table


def usable_mask(summary: pd.DataFrame) -> pd.Series:
    status = summary["status"] if "status" in summary else pd.Series("ok", index=summary.index)
    return ~status.isin(UNUSABLE)


def as_number(column: pd.Series) -> pd.Series | None:
    """A column as floats (booleans as 0/1, so their mean is a fraction; NaN stays NaN), or None
    for a column of text."""
    if pd.api.types.is_bool_dtype(column) or pd.api.types.is_numeric_dtype(column):
        return column.astype(float)
    values = column.dropna()
    if len(values) and values.map(lambda v: isinstance(v, (bool, np.bool_))).all():
        return column.map(lambda v: float(v) if isinstance(v, (bool, np.bool_)) else np.nan)
    if len(values) and values.map(lambda v: str(v) in ("True", "False")).all():  # read back from a CSV
        return column.map({"True": 1.0, "False": 0.0, True: 1.0, False: 0.0})
    return None


def measured_columns(summary: pd.DataFrame) -> dict[str, pd.Series]:
    """The measured quantities of a summary, as float columns."""
    out = {}
    for name in summary.columns:
        if name in GROUP_KEYS or name in SETTINGS or name == "status":
            continue
        values = as_number(summary[name])
        if values is not None and values.notna().any():
            out[name] = values
    return out


def sem(values) -> float:
    """The standard error of the mean of these members: their std (ddof=1) over sqrt(n), n the
    members with a number; NaN with fewer than two, for one packing says nothing about the spread."""
    values = pd.Series(values, dtype=float).dropna()
    n = len(values)
    return float(values.std(ddof=1) / math.sqrt(n)) if n >= 2 else math.nan


def statistics(values: pd.DataFrame) -> dict[str, float]:
    """mean, std (ddof=1), sem and n of each column over its finite values."""
    finite = values.where(np.isfinite(values))
    n = finite.count()
    mean = finite.mean()
    std = finite.std(ddof=1)  # NaN for n = 1: one packing says nothing about the spread
    sem = std / np.sqrt(n)
    out = {}
    for name in values.columns:
        out.update({f"{name}_mean": mean[name], f"{name}_std": std[name], f"{name}_sem": sem[name],
                    f"{name}_n": int(n[name])})
    return out


def ensemble(summary: pd.DataFrame) -> pd.DataFrame:
    """One row per grid point (GROUP_KEYS) with each measured quantity's mean, std, sem and n over
    its usable members, and the members' bookkeeping (module docstring)."""
    table = with_point_columns(summary)
    usable = usable_mask(table)
    measured = pd.DataFrame(measured_columns(table), index=table.index)
    # an unusable member's numbers never enter a mean, even if a row carried some
    measured = measured.where(usable, np.nan)
    rows = []
    for keys, group in table.groupby(GROUP_KEYS, sort=True, dropna=False):
        n_members = len(group)
        n_usable = int(usable[group.index].sum())
        asked = group["n_asked"].max() if "n_asked" in group and group["n_asked"].notna().any() else n_members
        row = dict(zip(GROUP_KEYS, keys))
        row.update(n_members=n_members, n_usable=n_usable, n_asked=int(asked),
                   incomplete=bool(n_usable < asked),
                   statuses=", ".join(f"{s} x{c}" for s, c in group["status"].value_counts().items())
                   if "status" in group else "")
        if "beyond_law" in group:
            row["n_beyond_law"] = int(group["beyond_law"].eq(True).sum())
        if "key" in group:
            row["failed_members"] = "; ".join(group.loc[~usable[group.index], "key"])
        row.update(statistics(measured.loc[group.index]))
        rows.append(row)
    columns = list(rows[0]) if rows else GROUP_KEYS + ["n_members", "n_usable", "n_asked", "incomplete"]
    return pd.DataFrame(rows, columns=columns)


def asked_per_point(keys) -> dict[str, int]:
    """How many runs (seeds) a campaign asks for at each point, from its run keys."""
    out: dict[str, int] = {}
    for key in keys:
        out[point_of(key)] = out.get(point_of(key), 0) + 1
    return out


#: The columns a state gives every run made from it (summarise.state_rows).
STATE_COLUMNS = ("P0", "c_sound", "c_max", "v_max_1d", "over_yield_fraction", "elastic_over_yield_fraction",
                 "state_yielded_fraction", "stress_ratio", "area_fraction", "coordination", "channel_length",
                 "channel_width", "granule_mass", "rho_0")


def state_ensemble(summary: pd.DataFrame) -> pd.DataFrame:
    """One row per (law, P0_target, jam, state setting) over the campaign's distinct states: the
    states' own quantities (bounds, yielded fractions, stress ratio, ...), whatever their runs gave
    (a state's numbers stand even where an impact from it failed). u_p is NaN in these rows."""
    if "state" not in summary:
        return ensemble(summary.iloc[:0])
    states = with_point_columns(summary).drop_duplicates("state")
    keep = ["law", "P0_target", "jam", "state", *[c for c in STATE_COLUMNS if c in states]]
    states = states[keep].assign(u_p=np.nan, status="ok", point=states["state"].map(point_of))
    return ensemble(states)
