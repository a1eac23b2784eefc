"""The rules that judge the study's findings, and the scorecard that applies them to a campaign.

    load_findings(path)                                  -> [Finding], from findings.toml (refused with
                                                            one line naming the file and the key)
    scorecard(ensemble, summary, states_dir, findings)   -> [Section(name, [Row])], one per swept setting

findings.toml holds the findings: each a statement, the quantity it is judged on and the rule
(a function below, registered by @rule, with its parameters). Every rule was fixed before any
number was seen: a quantity "is consistent with" a value when its 2-standard-error interval (the
seed-to-seed sem of an ensemble mean, or a fit's error) reaches it, and the study's words are read
by TOLERANCES. A rule raises evidence.Missing where the campaign lacks the runs, pressures or errors
it needs: that, and only that, is "cannot test"; any other exception is a fault and propagates.
"""

from __future__ import annotations

import inspect
import math
import re
import tomllib
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from postprocess.campaign import width
from postprocess.campaign.ensemble import with_point_columns
from postprocess.campaign.powerlaw import PowerLaw, power_law_fit
from postprocess.study.evidence import (POINT, Evidence, Measured, Missing, fitted, kpa, listing, over_states,
                                        setting_label, settings)
from protocol.study import FIRST_GRANULE

AGREE, DISAGREE, CANNOT = "agree", "disagree", "cannot test"
FINDINGS_FILE = Path(__file__).with_name("findings.toml")
#: Standard errors that make "consistent with".
SIGMAS = 2.0
#: "about X" / "nearly X": X / 1.25 to 1.25 X.
ABOUT = 1.25
#: "agrees closely" / "agrees well": within 5%.
CLOSE = 0.05
#: "considerably slower": at least 10% slower.
CONSIDERABLY = 0.10
#: "comparable to": within a factor of 2.
COMPARABLE = 2.0
#: "an order of magnitude above": 10 times, within half a decade (a factor sqrt(10)).
DECADE = math.sqrt(10)
#: An exponent that equals its target to this is consistent with it whatever its error: a paired
#: fit of exact power laws has no spread, and its exponent carries only the fits' round-off.
ROUND_OFF = 1e-12


@dataclass(frozen=True)
class Tolerance:
    reading: str  # how the word is read, of a reference X
    region: Callable[[float], tuple[float, float]]


#: The study's words for "near a value", each read as a region around the reference X.
TOLERANCES = {
    "about": Tolerance(f"X/{ABOUT:g} to {ABOUT:g} X", lambda x: (x / ABOUT, x * ABOUT)),
    "close to": Tolerance(f"within {CLOSE:.0%} of X", lambda x: (x * (1 - CLOSE), x * (1 + CLOSE))),
    "comparable to": Tolerance(f"within a factor {COMPARABLE:g} of X", lambda x: (x / COMPARABLE, x * COMPARABLE)),
    "an order of magnitude above": Tolerance("10 X within half a decade", lambda x: (10 * x / DECADE, 10 * x * DECADE)),
    "considerably below": Tolerance(f"at least {CONSIDERABLY:.0%} below X",
                                    lambda x: (-math.inf, x * (1 - CONSIDERABLY))),
}


def region(tolerance: str, reference: float) -> tuple[float, float]:
    return TOLERANCES[tolerance].region(float(reference))


def region_words(tolerance: str, reference: float) -> str:
    lo, hi = region(tolerance, reference)
    read = f"at most {hi:.3g}" if lo == -math.inf else f"{lo:.3g} to {hi:.3g}"
    return f"{tolerance} {reference:g} (read as {read})"


# --- the rules' arithmetic ------------------------------------------------------------------------

def reaches(m: Measured, lo: float, hi: float) -> bool:
    """The 2-sem interval of m meets [lo, hi]."""
    return m.mean + SIGMAS * m.err >= lo and m.mean - SIGMAS * m.err <= hi


def clears(m: Measured, x: float) -> bool:
    """The 2-sem interval of m lies above x."""
    return m.mean - SIGMAS * m.err > x


def fit_consistent(fit: PowerLaw, target: float) -> bool:
    return abs(fit.exponent - target) <= SIGMAS * fit.stderr + ROUND_OFF


def fit_above(fit: PowerLaw, x: float) -> bool:
    return fit.exponent - SIGMAS * fit.stderr > x


def number(value) -> float:
    """A parameter's number: a float, or a fraction written as text ("1/6")."""
    return float(Fraction(value)) if isinstance(value, str) else float(value)


def at_pressure(values: dict[float, Measured], P0: float, what: str) -> Measured:
    match = [m for p, m in values.items() if np.isclose(p, P0)]
    if not match:
        raise Missing(f"no {what} at {kpa(P0)}")
    return match[0]


def piston(ev: Evidence, law: str, u_p, below=None) -> float:
    """A rule's piston speed: a number, or "weakest" (the campaign's weakest, Missing unless it is
    below `below` when that is given)."""
    if u_p != "weakest":
        return float(u_p)
    weakest = ev.weakest(law)
    if below is not None and weakest >= below:
        raise Missing(f"the campaign's weakest piston is {weakest:g} m/s, not below {below:g} m/s")
    return weakest


# --- the rules: each f(ev, **params) -> Outcome, or Missing -----------------------------------------

@dataclass(frozen=True)
class Outcome:
    ours: str  # our number(s) with their uncertainty
    agrees: bool
    note: str = ""  # what the numbers add to the verdict


@dataclass(frozen=True)
class Rule:
    judge: Callable[..., Outcome]
    words: str  # the rule in words, a template over its parameters (shown)
    across: bool = False  # compares the campaign's settings: judged once over the whole campaign


RULES: dict[str, Rule] = {}


def rule(words: str, across: bool = False):
    def register(judge):
        RULES[judge.__name__] = Rule(judge, words, across)
        return judge
    return register


@rule("the mean over the states, ± {sigmas} sem, reaches {lo}-{hi}")
def hydrostatic(ev: Evidence, *, lo, hi):
    states = ev.state_column(None, "stress_ratio")
    m = over_states(states["stress_ratio"])
    ok = reaches(m, lo, hi)
    note = ""
    if not ok and m.mean > hi:
        note = ("our jam controls each wall pair's pressure, so the state is closer to hydrostatic than the study's"
                if "jam" in states and (states["jam"] == "hydrostatic").all() else "closer to hydrostatic")
    return Outcome(f"sigma_yy/sigma_xx = {m} over states", ok, note)


def yield_fractions(ev: Evidence) -> dict[float, Measured]:
    states = ev.state_column("brake", "over_yield_fraction")
    return {float(P0): over_states(g["over_yield_fraction"]) for P0, g in states.groupby("P0_target")}


@rule("the Brake states' mean at {P0}, ± {sigmas} sem, is {region}")
def yield_fraction(ev: Evidence, *, P0, tolerance, reference):
    m = at_pressure(yield_fractions(ev), P0, "Brake state")
    return Outcome(str(m), reaches(m, *region(tolerance, reference)))


@rule("the exponent over P0 of the Brake states' means (weighted by their sems) is above 0 by {sigmas} errors")
def yield_fraction_rises(ev: Evidence):
    fractions = yield_fractions(ev)
    fit = fitted(power_law_fit(list(fractions), [m.mean for m in fractions.values()],
                               [m.sem for m in fractions.values()]), "the yielded fraction over P0")
    return Outcome(f"{listing(fractions)}; exponent over P0 {fit}", fit_above(fit, 0))


def pair_counts(network: dict) -> np.ndarray:
    """[[yielded, all] of the granule contacts with a small granule, [yielded, all] of big-big ones]."""
    id1, id2 = network["contact_id1"].astype(int), network["contact_id2"].astype(int)
    between = (id1 >= FIRST_GRANULE) & (id2 >= FIRST_GRANULE)
    r = network["radius"]
    smaller = np.minimum(r[id1[between] - FIRST_GRANULE], r[id2[between] - FIRST_GRANULE])
    small = smaller < r.max() * (1 - 1e-9)
    yielded = network["contact_yielded"][between].astype(bool)
    return np.array([[yielded[small].sum(), small.sum()], [yielded[~small].sum(), (~small).sum()]], float)


@rule("the yielded share of contacts with a small granule exceeds the big-big one's by {sigmas} binomial errors "
      "(all Brake states' networks)")
def small_granules_yield_more(ev: Evidence):
    if ev.states_dir is None:
        raise Missing("needs the states' contact networks (states_dir)")
    counts = np.zeros((2, 2))
    for key in ev.states("brake")["state"]:
        network = ev.network(key)
        if network is None:
            raise Missing(f"no network for state {key}")
        counts += pair_counts(network)
    if counts[:, 1].min() == 0:
        raise Missing("the networks lack one of the pair kinds")
    p = counts[:, 0] / counts[:, 1]
    sigma = math.sqrt(sum(pi * (1 - pi) / ni for pi, ni in zip(p, counts[:, 1])))
    return Outcome(f"yielded: {p[0]:.1%} of contacts with a small granule, {p[1]:.1%} of big-big "
                   f"(difference {p[0] - p[1]:+.1%} ± {sigma:.1%})", p[0] - p[1] > SIGMAS * sigma)


@rule("none: the summary does not measure {what}")
def not_in_summary(ev: Evidence, *, what):
    raise Missing("a statement to judge on the figures of the front profiles, not on a number")


def threshold_speeds(ev: Evidence, row) -> list[tuple[float, Measured]]:
    """The point's front speeds by threshold (v_front@X columns), slowest threshold first."""
    names = [c[: -len("_mean")] for c in row.index if re.fullmatch(r"v_front@[0-9.e+-]+_mean", c)
             and np.isfinite(row[c])]
    return sorted(((float(c.split("@")[1]), ev.value(row, c)) for c in names), key=lambda p: p[0])


@rule("at {u_p}, the pressure nearest {P0}: the front speeds fall as the threshold rises (within {sigmas} "
      "combined errors) and the {faster} and {slower} m/s fronts differ by 0 to {about} x {gap} m/s")
def thresholds(ev: Evidence, *, law, u_p, P0, faster, slower, gap):
    rows = ev.at(law, u_p, "v_s")
    row = rows.iloc[int(np.argmin(np.abs(rows["P0_target"].astype(float) - P0)))]
    speeds = threshold_speeds(ev, row)
    ends = dict(speeds)
    if len(speeds) < 2 or faster not in ends or slower not in ends:
        raise Missing(f"no fronts at the thresholds {faster:g} and {slower:g} m/s at {u_p:g} m/s")
    ordered = all(slow.mean - fast.mean <= SIGMAS * math.hypot(slow.err, fast.err)
                  for (_, fast), (_, slow) in zip(speeds, speeds[1:]))
    difference = ends[faster].mean - ends[slower].mean
    return Outcome("; ".join(f"{t:g} m/s: {m}" for t, m in speeds) + f" at {kpa(row['P0_target'])}",
                   ordered and 0 < difference <= ABOUT * gap,
                   f"the speeds {'fall' if ordered else 'do not fall'} with the threshold; the two fronts differ "
                   f"by {difference:.0f} m/s")


@rule("the exponent of {column} over P0 ({law}, {u_p}) is within {sigmas} errors of {target}")
def p0_exponent(ev: Evidence, *, law, u_p, column, target, below=None):
    speed = piston(ev, law, u_p, below)
    fit = ev.p0_fit(law, speed, column)
    return Outcome(f"exponent {fit} at {speed:g} m/s", fit_consistent(fit, number(target)))


@rule("the exponent of {column} over P0 ({law}, {u_p}) is above 0 by {sigmas} errors")
def p0_exponent_rises(ev: Evidence, *, law, u_p, column):
    fit = ev.p0_fit(law, float(u_p), column)
    return Outcome(f"exponent {fit} at {u_p:g} m/s", fit_above(fit, 0))


@rule("the exponent of {column} over P0 ({law}, {u_p}) is above 0 by {sigmas} errors and below {weak}")
def small_p0_dependence(ev: Evidence, *, law, u_p, column, weak):
    fit = ev.p0_fit(law, float(u_p), column)
    return Outcome(f"exponent {fit} at {u_p:g} m/s", fit_above(fit, 0) and fit.exponent < number(weak))


@rule("at every pressure, the exponent of {column} over u_p > {above} m/s ({law}) is within {sigmas} errors "
      "of {target}")
def u_p_exponent(ev: Evidence, *, law, above, column, target):
    points = ev.ens[(ev.ens["law"] == law) & (ev.ens["u_p"].astype(float) > above)]
    if points.empty or f"{column}_mean" not in points:
        raise Missing(f"no {law} runs above {above:g} m/s with {column}")
    fits = {}
    for P0, rows in points.groupby("P0_target"):
        rows = rows[np.isfinite(rows[f"{column}_mean"].astype(float))]
        fits[float(P0)] = ev.fit_over(rows, "u_p", column, f"{law} {column} over u_p > {above:g} m/s at {kpa(P0)}")
    return Outcome("; ".join(f"{kpa(P0)}: {f}" for P0, f in fits.items()),
                   all(fit_consistent(f, number(target)) for f in fits.values()))


def crossing(exponents: list[tuple[float, float]], half: float, lo: float, hi: float):
    """Where the exponents (by u_p) fall below half, in words, and whether that is in [lo, hi]
    (None: outside the campaign's speeds, which does not decide)."""
    if exponents[0][1] < half:
        u = exponents[0][0]
        return f"below the campaign's weakest piston, {u:g} m/s", None if u > lo else False
    pair = next(((a, b) for a, b in zip(exponents, exponents[1:]) if b[1] < half), None)
    if pair is None:
        u = exponents[-1][0]
        return f"above the campaign's fastest, {u:g} m/s", None if u < hi else False
    (u1, b1), (u2, b2) = pair
    u_t = math.exp(math.log(u1) + (half - b1) / (b2 - b1) * (math.log(u2) - math.log(u1)))
    return f"at {u_t:.3g} m/s", lo <= u_t <= hi


@rule("the exponent of {column} over P0 ({law}) falls to half of {weak} between {lo} and {hi} m/s "
      "(interpolated in log u_p between the campaign's speeds)")
def p0_exponent_halves(ev: Evidence, *, law, column, weak, lo, hi):
    exponents = []
    for u in ev.speeds(law):
        try:
            exponents.append((u, ev.p0_fit(law, u, column).exponent))
        except Missing:  # a speed without an exponent: the others decide
            continue
    if len(exponents) < 2:
        raise Missing("fewer than two piston speeds with an exponent over P0")
    where, ok = crossing(exponents, number(weak) / 2, lo, hi)
    if ok is None:
        raise Missing(f"the exponent over P0 falls to half {where}, which does not decide against {lo:g}-{hi:g} m/s")
    return Outcome("by u_p (m/s): " + "; ".join(f"{u:g}: {b:.3f}" for u, b in exponents), ok,
                   f"the exponent falls to half {where}")


def law_ratios(ev: Evidence, speeds: list[float], tolerance: str, reference: float) -> Outcome:
    """v_s(Brake) / v_s(Hertz) per pressure at each speed, each judged against the tolerance."""
    ratios, lacking = {}, []
    for u_p in speeds:
        try:
            brake, hertz = ev.per_pressure("brake", u_p, "v_s"), ev.per_pressure("hertz", u_p, "v_s")
        except Missing:  # a speed where a law made no front: judged on the others, and said
            lacking.append(f"{u_p:g}")
            continue
        for P0 in sorted(set(brake) & set(hertz)):
            ratios[(u_p, P0)] = ev.paired_ratio(("brake", u_p, "v_s"), ("hertz", u_p, "v_s"), P0)
    if not ratios:
        raise Missing(f"no pressure with both laws' front speeds at {', '.join(f'{u:g}' for u in speeds)} m/s")
    ok = all(reaches(r, *region(tolerance, reference)) for r in ratios.values())
    return Outcome(ratio_listing(ratios), ok,
                   f"no front speed of both laws at {', '.join(lacking)} m/s" if lacking else "")


def ratio_listing(ratios: dict) -> str:
    """Every pressure's ratio at one piston speed; their range per speed at several."""
    speeds = sorted({u for u, _ in ratios})
    if len(speeds) == 1:
        return f"{speeds[0]:g} m/s: " + "; ".join(f"{kpa(P0)}: {r}" for (_, P0), r in ratios.items())
    parts = []
    for u in speeds:
        at = [r for (v, _), r in ratios.items() if v == u]
        parts.append(f"{u:g} m/s: {min(r.mean for r in at):.3g}-{max(r.mean for r in at):.3g} "
                     f"({len(at)} P0, errors up to {max(r.err for r in at):.2g})")
    return "; ".join(parts)


@rule("v_s(Brake) / v_s(Hertz), each packing's own ratio averaged, ± {sigmas} sem, is {region} at every "
      "pressure at {u_p}")
def law_ratio(ev: Evidence, *, u_p, tolerance, reference, below=None):
    return law_ratios(ev, [piston(ev, "brake", u_p, below)], tolerance, reference)


@rule("v_s(Brake) / v_s(Hertz), each packing's own ratio averaged, ± {sigmas} sem, is {region} at every "
      "pressure and every u_p above {above} m/s")
def law_ratio_above(ev: Evidence, *, above, tolerance, reference):
    speeds = [u for u in ev.speeds("brake") if u > above]
    if not speeds:
        raise Missing(f"no runs above {above:g} m/s")
    return law_ratios(ev, speeds, tolerance, reference)


def rise_over(ev: Evidence, law: str, slow: float, fast: float, expected: float) -> Outcome:
    """The mean over pressures of v_s(fast) / v_s(slow), with the larger of its scatter's sem and
    the pressures' own errors propagated (a scatter smaller than each point's error would
    understate it), against 1 + about expected."""
    fasts, slows = ev.per_pressure(law, fast, "v_s"), ev.per_pressure(law, slow, "v_s")
    ratios = {P0: ev.paired_ratio((law, fast, "v_s"), (law, slow, "v_s"), P0) for P0 in sorted(set(fasts) & set(slows))}
    if not ratios:
        raise Missing(f"no pressure with {law} front speeds at both {slow:g} and {fast:g} m/s")
    scatter = over_states(pd.Series([r.mean for r in ratios.values()]))
    propagated = math.sqrt(sum(r.err**2 for r in ratios.values())) / len(ratios)
    sem = max(scatter.sem if np.isfinite(scatter.sem) else 0.0, propagated)
    mean = Measured(scatter.mean, sem if sem > 0 else math.nan, len(ratios))
    return Outcome(f"v_s({fast:g})/v_s({slow:g}): {listing(ratios)}; mean over P0 {mean}",
                   reaches(mean, 1 + expected / ABOUT, 1 + expected * ABOUT),
                   f"v_s rises by {mean.mean - 1:+.1%}; expected {expected:+.1%}")


@rule("the mean over P0 of v_s({fast}) / v_s({slow}) ({law}), ± {sigmas} errors, is 1 + about {rise} "
      "(the rise read as its value / {about} to {about} x)")
def rise_about(ev: Evidence, *, law, slow, fast, rise):
    return rise_over(ev, law, slow, fast, rise)


@rule("the mean over P0 of v_s({fast}) / v_s({slow}) ({law}), ± {sigmas} errors, is about ({fast}/{slow})^({exponent}) "
      "(the rise read as its value / {about} to {about} x)")
def rise_as_power(ev: Evidence, *, law, slow, fast, exponent):
    return rise_over(ev, law, slow, fast, (fast / slow) ** number(exponent) - 1)


def paired_ratios(ev: Evidence, law: str, u_p: float, top: str, bottom: str) -> dict[float, Measured]:
    """top / bottom at every pressure of law at u_p, each packing's own ratio averaged."""
    pressures = ev.at(law, u_p, top)["P0_target"].astype(float)
    ev.at(law, u_p, bottom)  # Missing when no run has it
    return {P0: ev.paired_ratio((law, u_p, top), (law, u_p, bottom), P0) for P0 in pressures}


@rule("{column} / {bound} ({law}, {u_p}), each packing's own ratio averaged, ± {sigmas} sem, is {region} at "
      "every pressure")
def ratio_to_bound(ev: Evidence, *, law, u_p, column, bound, tolerance, reference):
    ratios = paired_ratios(ev, law, float(u_p), column, bound)
    return Outcome(f"{column} / {bound}: {listing(ratios)}",
                   all(reaches(r, *region(tolerance, reference)) for r in ratios.values()))


@rule("{bound} / {column} ({law}, {u_p}), each packing's own ratio averaged, exceeds 1 by {sigmas} sem at every "
      "pressure")
def bound_exceeds(ev: Evidence, *, law, u_p, column, bound, below=None):
    speed = piston(ev, law, u_p, below)
    ratios = paired_ratios(ev, law, speed, bound, column)
    return Outcome(f"{bound} / {column} at {speed:g} m/s: {listing(ratios)}",
                   all(clears(r, 1) for r in ratios.values()))


@rule("the exponents of {column} and {bound} over P0 ({law}, {u_p}) are within {sigmas} combined errors")
def same_p0_exponent(ev: Evidence, *, law, u_p, column, bound, below=None):
    speed = piston(ev, law, u_p, below)
    measured, predicted = ev.p0_fit(law, speed, column), ev.p0_fit(law, speed, bound)
    ok = abs(measured.exponent - predicted.exponent) <= SIGMAS * math.hypot(measured.stderr, predicted.stderr)
    return Outcome(f"exponents over P0 at {speed:g} m/s: {column} {measured}, {bound} {predicted}", ok)


@rule("{column} ({law}, {u_p}), ± {sigmas} sem, is {region} at every pressure")
def each_pressure(ev: Evidence, *, law, u_p, column, tolerance, reference):
    values = ev.per_pressure(law, float(u_p), column)
    return Outcome(listing(values), all(reaches(m, *region(tolerance, reference)) for m in values.values()))


@rule("the std / mean over P0 of the mean {column} ({law}, {u_p}) is under {spread}")
def coalesce(ev: Evidence, *, law, u_p, column, spread):
    values = ev.per_pressure(law, float(u_p), column)
    if len(values) < 2:
        raise Missing(f"fewer than two pressures at {u_p:g} m/s")
    means = np.array([m.mean for m in values.values()])
    scatter = float(np.std(means, ddof=1) / np.mean(means))
    listed = f"mean {column}: " + "; ".join(f"{kpa(P0)}: {m.mean:.4g}" for P0, m in values.items())
    return Outcome(f"{listed}; std / mean over P0 {scatter:.2%}", scatter < spread)


def state_contacts(ev: Evidence, state) -> float:
    """A state's granule-granule contacts: from its network, else its coordination and granule count."""
    network = ev.network(state["state"])
    if network is not None:
        return float(np.sum((network["contact_id1"] >= FIRST_GRANULE) & (network["contact_id2"] >= FIRST_GRANULE)))
    granules = re.search(r"~N=(\d+)", str(state["state"]))
    if granules is None or not np.isfinite(float(state.get("coordination", math.nan))):
        raise Missing("needs the states' networks or their coordination and granule count")
    return float(state["coordination"]) * int(granules.group(1)) / 2


def contacts_per_metre(ev: Evidence, law: str) -> dict[float, float]:
    """Granule-granule contacts of the states per metre of channel, by P0 (mean over seeds)."""
    out: dict[float, list] = {}
    for _, state in ev.states(law).iterrows():
        length = float(state.get("channel_length", state.get("length", math.nan)))
        if not np.isfinite(length):
            raise Missing(f"no channel length for state {state['state']}")
        out.setdefault(float(state["P0_target"]), []).append(state_contacts(ev, state) / length)
    return {P0: float(np.mean(v)) for P0, v in out.items()}


@rule("{column} ({law}, {u_p}), ± {sigmas} sem, is under {share} of the state's contacts per metre at every "
      "pressure")
def no_new_contacts(ev: Evidence, *, law, u_p, column, share):
    rates = ev.per_pressure(law, float(u_p), column)
    per_metre = contacts_per_metre(ev, law)
    if not set(rates) <= set(per_metre):
        raise Missing(f"no {law} state at some pressure of the runs")
    shares = {P0: Measured(m.mean / per_metre[P0], m.sem / per_metre[P0], m.n) for P0, m in rates.items()}
    return Outcome(f"{column}: {listing(rates)}; of the state's contacts per m: "
                   + "; ".join(f"{kpa(P0)}: {s.mean:.2%}" for P0, s in shares.items()),
                   all(s.mean - SIGMAS * s.err < share for s in shares.values()))


def width_change(v) -> str:
    """'v_s +2.8% to +5.5% (12 of 12 points beyond 2 errors)'."""
    return (f"{v['quantity']} {v['relative_min']:+.1%} to {v['relative_max']:+.1%} "
            f"({v['beyond']} of {v['points']} points beyond {SIGMAS:g} errors)")


@rule("every quantity the shock makes in the width table (postprocess/campaign/width.py), the channel twice "
      "as wide as the narrowest against the narrowest: a quantity changes when more of its points lie beyond "
      "{sigmas} standard errors of the difference than the packings' scatter alone gives {chance} of the time; "
      "the finding agrees when none changes", across=True)
def width_unchanged(ev: Evidence):
    table = width.comparisons(ev.summary)
    if table.empty:
        raise Missing("no grid point run at two channel widths")
    verdicts = width.doublings(width.verdicts(table[table["kind"] == "run"]))
    verdicts = verdicts[verdicts["points"] > 0]
    if verdicts.empty:
        raise Missing("no grid point run at a width and at twice it, with two packings each")
    study = verdicts[verdicts["narrow"] == verdicts["narrow"].min()]  # the study's channel and one twice as wide
    changed = study[study["changed"]]
    a, b = study["narrow"].iloc[0], study["wide"].iloc[0]
    ours = (f"{b:g} m against {a:g} m: " + ("; ".join(width_change(v) for _, v in changed.iterrows())
                                            if not changed.empty else "no quantity changes")
            + f"; within the scatter: {', '.join(study.loc[~study['changed'], 'quantity']) or 'none'}")
    wider = verdicts[(verdicts["narrow"] > a) & verdicts["changed"]]
    note = "; ".join(f"{d['wide']:g} m against {d['narrow']:g} m still changes {width_change(d)}"
                     for _, d in wider.iterrows())
    return Outcome(ours, changed.empty, note)


# --- the findings as data -------------------------------------------------------------------------

class FindingsError(ValueError):
    """A findings file the scorecard cannot use; the message names the file and the key."""


@dataclass(frozen=True)
class Finding:
    id: str
    statement: str
    quantity: str
    unit: str
    rule: str
    params: dict = field(default_factory=dict)

    def words(self) -> str:
        """The rule in words, with this finding's parameters."""
        return RULES[self.rule].words.format(**shown(self.params))


def shown(params: dict) -> dict:
    """The parameters as the rules' words print them, beside the constants the words name."""
    out = {"sigmas": f"{SIGMAS:g}", "about": f"{ABOUT:g}", "close": f"{CLOSE:.0%}", "chance": f"{width.CHANCE:.2%}"}
    for name, value in params.items():
        out[name] = f"{value:g}" if isinstance(value, (int, float)) else str(value)
    if "law" in params:
        out["law"] = str(params["law"]).capitalize()
    if "P0" in params:
        out["P0"] = kpa(params["P0"])
    if "rise" in params:
        out["rise"] = f"{params['rise']:+.1%}"
    for name in ("share", "spread"):
        if name in params:
            out[name] = f"{params[name]:.0%}"
    if "u_p" in params:
        out["u_p"] = piston_words(params["u_p"], params.get("below"))
    if "tolerance" in params:
        out["region"] = region_words(params["tolerance"], params.get("reference", 1.0))
    return out


def piston_words(u_p, below=None) -> str:
    if u_p != "weakest":
        return f"{u_p:g} m/s"
    return "the campaign's weakest u_p" + (f", if below {below:g} m/s" if below is not None else "")


def is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def is_fraction(value) -> bool:
    try:
        return is_number(value) or (isinstance(value, str) and Fraction(value) is not None)
    except (ValueError, ZeroDivisionError):
        return False


#: What each parameter of a rule must be: a test and its words.
PARAMETERS = {
    "law": (lambda v: v in ("hertz", "brake"), "'hertz' or 'brake'"),
    "tolerance": (lambda v: v in TOLERANCES, f"one of {', '.join(map(repr, TOLERANCES))}"),
    "u_p": (lambda v: is_number(v) or v == "weakest", "a piston speed (m/s) or 'weakest'"),
    **{name: (is_fraction, "a number or a fraction such as \"1/6\"") for name in ("target", "weak", "exponent")},
    **{name: (lambda v: isinstance(v, str) and v != "", "a text") for name in ("column", "bound", "what")},
    **{name: (is_number, "a number") for name in ("P0", "lo", "hi", "above", "below", "slow", "fast", "rise",
                                                  "gap", "faster", "slower", "spread", "share", "reference")},
}
REQUIRED = ("statement", "quantity", "unit", "rule")


def finding_of(path: Path, fid: str, table) -> Finding:
    """One table of the findings file as a Finding, or FindingsError naming the file and the key."""
    def refuse(key: str, why: str):
        raise FindingsError(f"{path}: {fid}{'.' + key if key else ''}: {why}")
    if not isinstance(table, dict):
        refuse("", "not a table")
    for key in REQUIRED:
        if not isinstance(table.get(key), str) or not table[key].strip():
            refuse(key, "missing or not a text")
    for key in sorted(set(table) - set(REQUIRED) - {"params"}):
        refuse(key, f"not a key of a finding ({', '.join(REQUIRED)}, params)")
    if table["rule"] not in RULES:
        refuse("rule", f"unknown rule {table['rule']!r} (the rules: {', '.join(RULES)})")
    params = table.get("params", {})
    if not isinstance(params, dict):
        refuse("params", "not a table")
    check_params(table["rule"], params, refuse)
    return Finding(fid, table["statement"], table["quantity"], table["unit"], table["rule"], dict(params))


def check_params(name: str, params: dict, refuse):
    """The parameters fit the rule's signature, and each is of its kind (PARAMETERS)."""
    try:
        inspect.signature(RULES[name].judge).bind(None, **params)
    except TypeError as error:
        refuse("params", f"{error} (rule {name})")
    for key, value in params.items():
        test, words = PARAMETERS.get(key, (lambda v: True, ""))
        if not test(value):
            refuse(f"params.{key}", f"{value!r} is not {words}")


def load_findings(path=FINDINGS_FILE) -> list[Finding]:
    """The findings of the file, in its order (each table's name is the finding's id)."""
    path = Path(path)
    try:
        spec = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as error:
        raise FindingsError(f"{path}: {error}") from None
    return [finding_of(path, fid, table) for fid, table in spec.items()]


# --- the scorecard --------------------------------------------------------------------------------

@dataclass(frozen=True)
class Row:
    finding: Finding
    ours: str
    verdict: str
    rule: str  # the rule in words
    note: str  # what the numbers add, or why the campaign cannot test the finding


@dataclass(frozen=True)
class Section:
    name: str  # the setting's values; "" for a campaign that sweeps none
    rows: list[Row]


ACROSS = "across the settings"


def judge(finding: Finding, ev: Evidence) -> Row:
    """The finding's row: its rule applied to the evidence. Only Missing means "cannot test"."""
    words = finding.words()
    try:
        outcome = RULES[finding.rule].judge(ev, **finding.params)
    except Missing as why:
        return Row(finding, "-", CANNOT, words, str(why))
    return Row(finding, outcome.ours, AGREE if outcome.agrees else DISAGREE, words, outcome.note)


def setting_evidence(ensemble: pd.DataFrame, runs: pd.DataFrame, states_dir) -> Evidence:
    """The evidence of one setting: its runs and the ensemble's points they make."""
    points = with_point_columns(runs)["point"]
    return Evidence(ensemble[ensemble["point"].isin(points)], runs, states_dir)


def scorecard(ensemble: pd.DataFrame, summary: pd.DataFrame, states_dir=None,
              findings: list[Finding] | None = None) -> list[Section]:
    """Every finding judged by its rule: one section per value of the campaign's swept settings,
    the rules that compare settings in a last section of their own (in the one section of a
    campaign that sweeps none)."""
    findings = load_findings() if findings is None else findings
    whole = Evidence(ensemble, summary, states_dir, across=True)
    parts = settings(summary)
    single = len(parts) == 1
    sections = []
    for setting, runs in parts:
        ev = setting_evidence(ensemble, runs, states_dir)
        rows = [judge(f, whole if RULES[f.rule].across else ev) for f in findings if single or not RULES[f.rule].across]
        sections.append(Section(setting_label(setting), rows))
    if not single:
        sections.append(Section(ACROSS, [judge(f, whole) for f in findings if RULES[f.rule].across]))
    return sections
