"""The width study: every quantity a reader compares, each channel width against the narrowest and
against half its own width, at every grid point.

    comparisons(summary) -> one row per (quantity, grid point, narrow width, wide width): both means,
                            their sems and members, the difference, its standard error, z, and the
                            chance that a difference this far out is the packings' scatter alone
    verdicts(table)      -> one row per (quantity, narrow, wide): the points judged, those beyond
                            SIGMAS standard errors, the chance of that many, and whether the widening
                            changes the quantity
    wide_enough(verdicts)-> one row per quantity: the narrowest width from which every doubling leaves
                            it within its scatter, or "not reached"

Channels of different widths are different packings (a packing of 2,750 granules shares nothing with
one of 1,375 of the same seed), so their means are independent: the difference of two means has the
standard error hypot(sem_narrow, sem_wide), and its z = difference / that error follows Welch's t
(about 8 degrees of freedom with 5 packings each), not a normal law. A point is beyond the scatter
when |z| > SIGMAS. Over the points of one quantity some are beyond by chance alone (each with its own
probability, from its t); a widening changes the quantity when the number of points beyond is as
unlikely by chance as a single point beyond SIGMAS normal errors (CHANCE). Three u_p share each state,
so the quantities of the states (the packing before the impact) are compared per state, not per run.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from postprocess.campaign.ensemble import sem, usable_mask, with_point_columns

#: Standard errors of a difference beyond which a point differs (the scorecard's findings.SIGMAS).
SIGMAS = 2.0
#: The chance, by the packings' scatter alone, below which a count of points beyond SIGMAS errors
#: means a change: that of one normal difference beyond SIGMAS errors (4.55%).
CHANCE = float(2 * stats.norm.sf(SIGMAS))
#: Two widths in this ratio are a doubling.
DOUBLING = 2.0


@dataclass(frozen=True)
class Quantity:
    name: str  # as the tables print it
    unit: str
    words: str
    kind: str  # "run": made by the shock, one per run; "state": of the jammed packing, one per state
    column: str  # the summary's column, divided by the jammed width when per_width
    per_width: bool = False
    laws: tuple = ("hertz", "brake")  # the laws that have it


#: What a reader compares across widths. The extensive ones (W, the rate of new contacts) per metre
#: of jammed width, so that a channel twice as wide with the same physics gives the same number.
QUANTITIES = (
    Quantity("v_s", "m/s", "front speed of the lowest threshold", "run", "v_s"),
    Quantity("v_s, arrivals", "m/s", "the same front's speed from its arrival times", "run", "v_s_arrival"),
    Quantity("v(u_p/2)", "m/s", "speed of the u_p/2 front, the one that carries the momentum", "run", "v_front_half"),
    Quantity("p_dyn", "Pa", "dynamic pressure on the piston", "run", "dynamic_pressure"),
    Quantity("Delta E_p/W", "1", "plastic dissipation over the piston's work", "run", "dEp_over_W", laws=("brake",)),
    Quantity("W / w", "J/m", "the piston's work per metre of jammed width", "run", "W", per_width=True),
    Quantity("N_nc/m / w", "1/m^2", "new contacts per metre of front travel and per metre of width", "run",
             "N_nc_per_m", per_width=True),
    Quantity("max overlap / D", "1", "the largest overlap over its contact's diameter", "run", "max_overlap_fraction"),
    Quantity("P0", "Pa", "the state's confining pressure, measured", "state", "P0"),
    Quantity("area fraction", "1", "the jammed packing's area fraction", "state", "area_fraction"),
    Quantity("coordination", "1", "contacts per granule in the state", "state", "coordination"),
    Quantity("c_sound", "m/s", "the state's sound speed", "state", "c_sound"),
    Quantity("yielded fraction", "1", "contacts yielded (d_max > d_y) in the state at impact", "state",
             "state_yielded_fraction", laws=("brake",)),
)

_WIDTH_IN_KEY = re.compile(r"~(seed=[^~]*|N=\d+|W=[^~]*)")


def across_widths(key: str) -> str:
    """A run or state key without its seed, granule count and width: the runs a width study compares."""
    return _WIDTH_IN_KEY.sub("", str(key))


def values(summary: pd.DataFrame, q: Quantity) -> pd.DataFrame:
    """q's members: one row per usable run (or state) of q's laws, with `group` (the key without
    seed and width), `width` and `value`; non-finite values left out."""
    table = with_point_columns(summary)
    table = table[usable_mask(table) & table["law"].isin(q.laws)]
    if {q.column, "width"} - set(table) or (q.per_width and "channel_width" not in table) or table.empty:
        return pd.DataFrame(columns=["group", "law", "P0_target", "u_p", "width", "value"])
    if q.kind == "state":
        table = table.drop_duplicates(["state", "width"]).assign(u_p=math.nan, group=lambda t: t["state"].map(across_widths))
    else:
        table = table.assign(group=table["point"].map(across_widths))
    value = table[q.column].astype(float) / (table["channel_width"].astype(float) if q.per_width else 1.0)
    out = table[["group", "law", "P0_target", "u_p", "width"]].assign(value=value)
    return out[np.isfinite(out["value"])]


def pairs(widths: list[float]) -> list[tuple[float, float]]:
    """Every width against the narrowest, and every doubling."""
    out = {(widths[0], w) for w in widths[1:]}
    out |= {(a, b) for a in widths for b in widths if np.isclose(b, DOUBLING * a)}
    return sorted(out)


def welch(a: pd.Series, b: pd.Series) -> dict:
    """The difference of the means of b and a, its standard error, z, the degrees of freedom of
    Welch's t and the chance of |t| > SIGMAS (NaN without two members each). A difference with no
    scatter at all (both sems 0) is exact: beyond when nonzero, with no chance."""
    na, nb = len(a), len(b)
    diff = float(b.mean() - a.mean())
    va, vb = sem(a) ** 2, sem(b) ** 2
    se = math.sqrt(va + vb)
    if se == 0:
        return {"difference": diff, "se": 0.0, "z": 0.0 if diff == 0 else math.copysign(math.inf, diff),
                "dof": math.nan, "chance": 0.0}
    dof = (va + vb) ** 2 / (va**2 / (na - 1) + vb**2 / (nb - 1)) if na >= 2 and nb >= 2 else math.nan
    return {"difference": diff, "se": se, "z": diff / se, "dof": dof,
            "chance": float(2 * stats.t.sf(SIGMAS, dof)) if np.isfinite(dof) else math.nan}


def comparisons(summary: pd.DataFrame) -> pd.DataFrame:
    """One row per quantity, grid point (or state) and pair of widths (module docstring); empty when
    no point was run at two widths."""
    rows = []
    for q in QUANTITIES:
        members = values(summary, q)
        for group, at in members.groupby("group", sort=True):
            by_width = {w: g["value"] for w, g in at.groupby("width")}
            first = at.iloc[0]
            for a, b in pairs(sorted(by_width)):
                mean_a = float(by_width[a].mean())
                row = {"quantity": q.name, "unit": q.unit, "kind": q.kind, "law": first["law"],
                       "P0_target": float(first["P0_target"]), "u_p": float(first["u_p"]), "group": group,
                       "narrow": a, "wide": b, "n_narrow": len(by_width[a]), "n_wide": len(by_width[b]),
                       "mean_narrow": mean_a, "mean_wide": float(by_width[b].mean()),
                       "sem_narrow": sem(by_width[a]), "sem_wide": sem(by_width[b]), **welch(by_width[a], by_width[b])}
                row["relative"] = row["difference"] / abs(mean_a) if mean_a != 0 else math.nan
                row["beyond"] = bool(abs(row["z"]) > SIGMAS) if np.isfinite(row["se"]) else math.nan
                rows.append(row)
    return pd.DataFrame(rows)


def at_least(k: int, chances) -> float:
    """P(at least k of independent events with these chances happen) (the Poisson-binomial tail)."""
    p = np.zeros(len(chances) + 1)
    p[0] = 1.0
    for c in chances:
        p[1:] = p[1:] * (1 - c) + p[:-1] * c
        p[0] *= 1 - c
    return float(p[k:].sum())


def verdicts(table: pd.DataFrame) -> pd.DataFrame:
    """One row per quantity and pair of widths: the points judged (with two members each), those
    beyond SIGMAS errors, the chance of at least that many by the scatter alone, and `changed`
    (that chance below CHANCE); the range of the relative differences."""
    rows = []
    for (name, a, b), g in table.groupby(["quantity", "narrow", "wide"], sort=False):
        judged = g[np.isfinite(g["se"].astype(float))]
        k = int(judged["beyond"].astype(bool).sum())
        chance = at_least(k, judged["chance"].astype(float)) if len(judged) else math.nan
        rows.append({"quantity": name, "unit": g["unit"].iloc[0], "kind": g["kind"].iloc[0], "narrow": a, "wide": b,
                     "points": len(judged), "beyond": k, "expected": float(judged["chance"].sum()),
                     "chance": chance, "changed": bool(len(judged) and chance < CHANCE),
                     "relative_min": float(g["relative"].min()), "relative_max": float(g["relative"].max()),
                     "z_min": float(judged["z"].min()) if len(judged) else math.nan,
                     "z_max": float(judged["z"].max()) if len(judged) else math.nan})
    return pd.DataFrame(rows)


def doublings(verdicts_table: pd.DataFrame) -> pd.DataFrame:
    return verdicts_table[np.isclose(verdicts_table["wide"], DOUBLING * verdicts_table["narrow"])]


def wide_enough(verdicts_table: pd.DataFrame) -> pd.DataFrame:
    """One row per quantity: `from` the narrowest width from which every doubling judged leaves the
    quantity unchanged (NaN: not reached, the widest doubling still changes it), `widest` the widest
    width compared, and the doublings that change it."""
    rows = []
    for name, g in doublings(verdicts_table).groupby("quantity", sort=False):
        g = g[g["points"] > 0].sort_values("narrow")
        if g.empty:
            continue
        start = math.nan
        for _, d in g[::-1].iterrows():  # from the widest doubling down, while none changes the quantity
            if d["changed"]:
                break
            start = d["narrow"]
        rows.append({"quantity": name, "kind": g["kind"].iloc[0], "from": start, "widest": float(g["wide"].max()),
                     "changed_by": ", ".join(f"{a:g} -> {b:g} m" for a, b in g.loc[g["changed"], ["narrow", "wide"]]
                                             .itertuples(index=False))})
    return pd.DataFrame(rows, columns=["quantity", "kind", "from", "widest", "changed_by"])
