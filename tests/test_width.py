"""The width study's table (postprocess/campaign/width.py, results/NAME/width.md): synthetic campaigns
at 0.4, 0.8 and 1.6 m with a known width effect and a known scatter give known differences, errors,
z, verdicts and the width that is wide enough."""

from itertools import product
from math import comb, isclose, sqrt

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from postprocess.campaign import width
from postprocess.report.width_md import write_width
from postprocess.study import findings

WIDTHS = (0.4, 0.8, 1.6)
SEEDS = (1, 2, 3, 4, 5)
#: Each packing's offset in units of the scatter s: mean 0, sample variance 2.5, so that the sem of
#: 5 packings is s / sqrt(2) and the error of a difference of two widths' means exactly s.
OFFSETS = dict(zip(SEEDS, (-2.0, -1.0, 0.0, 1.0, 2.0)))
POINTS = list(product(("hertz", "brake"), (102e3, 212e3), (0.8, 10.0, 70.0)))
S_V = 3.0  # m/s, the front speed's scatter: the error of every difference of two widths' v_s
V_STEP = {0.4: 0.0, 0.8: 15.0, 1.6: 16.0}  # m/s: +15 (z = +5) from 0.4 to 0.8 m, +1 (z = +1/3) from 0.8 to 1.6 m


def campaign(v_s=lambda law, P0, u_p, w: V_STEP[w], p_dyn_step=0.10, widths=WIDTHS) -> pd.DataFrame:
    """Every point at every width over 5 packings. v_s = 500 m/s + v_s(...) + S_V x offset; p_dyn 2 MPa,
    p_dyn_step more for each doubling, scatter 0.2% of it; Delta E_p/W (Brake) 0.4, no effect, scatter
    0.005; W 100 J per metre of jammed width exactly; the states' area fraction 0.82 + 0.01 per doubling,
    scatter 0.0005. A packing's offset is the same at every width, so the differences are the effects."""
    rows = []
    for (law, P0, u_p), w, seed in product(POINTS, widths, SEEDS):
        o, doublings = OFFSETS[seed], np.log2(w / widths[0])
        n = int(1375 * w / 0.4)
        state = f"P0={P0 / 1e3:g}kPa~law={law}~seed={seed}~N={n}~W={w:g}m~L=4m~jam=hydrostatic"
        p_dyn = 2e6 * (1 + p_dyn_step) ** doublings
        rows.append({"key": f"{state}~u_p={u_p:g}mps~dt=2e-06", "state": state, "law": law, "P0_target": P0,
                     "P0": P0, "u_p": u_p, "seed": seed, "status": "ok", "width": w, "channel_width": 0.99 * w,
                     "v_s": 500 + v_s(law, P0, u_p, w) + S_V * o, "dynamic_pressure": p_dyn * (1 + 0.002 * o),
                     "dEp_over_W": 0.4 + 0.005 * o if law == "brake" else 0.0, "W": 100 * 0.99 * w * (1 + 0 * o),
                     "area_fraction": 0.82 + 0.01 * doublings + 0.0005 * o})
    return pd.DataFrame(rows)


def rows(table, quantity, a, b):
    return table[(table["quantity"] == quantity) & (table["narrow"] == a) & (table["wide"] == b)]


def test_known_differences_errors_and_z():
    table = width.comparisons(campaign())
    assert set(zip(table["narrow"], table["wide"])) == {(0.4, 0.8), (0.4, 1.6), (0.8, 1.6)}
    for (a, b), z in {(0.4, 0.8): 5.0, (0.4, 1.6): 16 / 3, (0.8, 1.6): 1 / 3}.items():
        v = rows(table, "v_s", a, b)
        assert len(v) == 12  # every grid point
        assert np.allclose(v["difference"], V_STEP[b] - V_STEP[a]) and np.allclose(v["se"], S_V)
        assert np.allclose(v["z"], z) and np.allclose(v["sem_narrow"], S_V / sqrt(2))
        assert np.allclose(v["relative"], (V_STEP[b] - V_STEP[a]) / (500 + V_STEP[a]))
        assert (v["n_narrow"] == 5).all() and (v["n_wide"] == 5).all()
        # equal scatter, 5 packings each: Welch's t has 8 degrees of freedom
        assert np.allclose(v["dof"], 8.0) and np.allclose(v["chance"], 2 * stats.t.sf(2.0, 8))


def test_extensive_quantities_are_per_metre_of_jammed_width_and_laws_without_them_are_left_out():
    table = width.comparisons(campaign())
    w = table[table["quantity"] == "W / w"]
    assert np.allclose(w["mean_narrow"], 100.0) and np.allclose(w["difference"], 0.0) and not w["beyond"].any()
    assert set(table.loc[table["quantity"] == "Delta E_p/W", "law"]) == {"brake"}  # Hertz dissipates nothing
    states = table[table["quantity"] == "area fraction"]
    assert len(rows(states, "area fraction", 0.4, 0.8)) == 4  # per state (law, P0), not per u_p
    assert states["u_p"].isna().all()
    assert np.allclose(rows(states, "area fraction", 0.4, 0.8)["z"], 0.01 / (0.0005 * 1.0))


def test_how_wide_is_wide_enough():
    verdicts = width.verdicts(width.comparisons(campaign()))
    enough = width.wide_enough(verdicts).set_index("quantity")
    assert enough.loc["v_s", "from"] == 0.8 and enough.loc["v_s", "changed_by"] == "0.4 -> 0.8 m"
    assert np.isnan(enough.loc["p_dyn", "from"]) and enough.loc["p_dyn", "widest"] == 1.6  # not reached
    assert enough.loc["Delta E_p/W", "from"] == 0.4 and enough.loc["W / w", "from"] == 0.4
    v = verdicts.set_index(["quantity", "narrow", "wide"])
    assert v.loc[("v_s", 0.4, 0.8), "beyond"] == 12 and v.loc[("v_s", 0.4, 0.8), "changed"]
    assert v.loc[("v_s", 0.8, 1.6), "beyond"] == 0 and not v.loc[("v_s", 0.8, 1.6), "changed"]
    assert v.loc[("Delta E_p/W", 0.4, 0.8), "points"] == 6


def test_a_widening_changes_a_quantity_only_beyond_what_chance_gives():
    """12 points, each beyond 2 errors by chance with p = 2 P(t_8 > 2) = 8.1%: at least 3 of 12 happen
    6.4% of the time (within the scatter), at least 4 1.1% (a change)."""
    p = 2 * stats.t.sf(2.0, 8)
    assert isclose(width.at_least(3, [p] * 12), 1 - sum(comb(12, k) * p**k * (1 - p) ** (12 - k) for k in range(3)))
    for beyond, changed in ((3, False), (4, True)):
        hit = set(POINTS[:beyond])
        table = width.comparisons(campaign(v_s=lambda *a: 3 * S_V if a[:3] in hit and a[3] > 0.4 else 0.0))
        v = width.verdicts(table).set_index(["quantity", "narrow", "wide"]).loc[("v_s", 0.4, 0.8)]
        assert (v["beyond"], v["changed"]) == (beyond, changed)


def test_the_tail_of_unequal_chances_against_enumeration():
    chances = [0.1, 0.3, 0.05, 0.2]
    brute = sum(np.prod([c if hit else 1 - c for c, hit in zip(chances, hits)])
                for hits in product((0, 1), repeat=4) if sum(hits) >= 2)
    assert isclose(width.at_least(2, chances), brute) and width.at_least(0, chances) == pytest.approx(1.0)


def test_one_level_of_errors_with_the_scorecard():
    assert width.SIGMAS == findings.SIGMAS and isclose(width.CHANCE, 0.0455, abs_tol=5e-5)


def test_a_difference_without_scatter_is_exact():
    exact = width.welch(pd.Series([1.0, 1.0]), pd.Series([2.0, 2.0]))
    assert exact["z"] == np.inf and exact["chance"] == 0.0
    assert width.welch(pd.Series([1.0, 1.0]), pd.Series([1.0, 1.0]))["z"] == 0.0
    assert np.isnan(width.welch(pd.Series([1.0]), pd.Series([1.0, 2.0]))["se"])  # one packing: no error


def test_unusable_runs_are_left_out():
    summary = campaign()
    broken = summary.index[(summary["width"] == 0.8) & (summary["seed"] == 5)]
    summary.loc[broken, "status"] = "blown-up"
    v = rows(width.comparisons(summary), "v_s", 0.4, 0.8)
    assert (v["n_wide"] == 4).all() and np.allclose(v["mean_wide"], 500 + 15 + S_V * (-2 - 1 + 0 + 1) / 4)


def test_the_scorecard_judges_the_study_s_doubling(tmp_path):
    f15 = [f for f in findings.load_findings() if f.id == "F15"]
    from postprocess.campaign.ensemble import ensemble
    def verdict(summary):
        (row,) = findings.scorecard(ensemble(summary), summary, None, f15)[-1].rows
        return row
    changed = verdict(campaign())
    assert changed.verdict == findings.DISAGREE and "v_s +3.0% to +3.0% (12 of 12" in changed.ours
    assert "p_dyn" in changed.ours and "still changes p_dyn" in changed.note  # 0.8 -> 1.6 m too
    assert "Delta E_p/W" in changed.ours.split("within the scatter:")[1]
    unchanged = verdict(campaign(v_s=lambda *a: 0.0, p_dyn_step=0.0))
    assert unchanged.verdict == findings.AGREE and "no quantity changes" in unchanged.ours
    # the narrowest doubling decides, whatever the wider one gives
    late = verdict(campaign(v_s=lambda *a: 15.0 if a[3] == 1.6 else 0.0, p_dyn_step=0.0))
    assert late.verdict == findings.AGREE and "1.6 m against 0.8 m still changes v_s" in late.note


def test_width_md(tmp_path):
    campaign().to_csv(tmp_path / "summary.csv", index=False)
    text = write_width(tmp_path).read_text()
    assert "| v_s [m/s] | 12/12 (1.0), **changed**, +3.0% to +3.0% |" in text
    assert text.count("| 0.8 m (widest compared: 1.6 m) |") == 1  # v_s
    assert "| p_dyn [Pa] |" in text and "not reached (widest compared: 1.6 m)" in text
    assert "| brake | 102 | 0.8 | 500.0 ± 2.1 (5) | 515.0 ± 2.1 (5) | 516.0 ± 2.1 (5) | +15.0 ± 3.0 (+3.0%), " \
           "**z = +5.0** | +16.0 ± 3.0 (+3.2%), **z = +5.3** | +1.0 ± 3.0 (+0.2%), z = +0.3 |" in text
    table = pd.read_csv(tmp_path / "width.csv")
    assert len(rows(table, "v_s", 0.8, 1.6)) == 12
    one = tmp_path / "one"
    one.mkdir()
    campaign(widths=(0.4,)).to_csv(one / "summary.csv", index=False)
    assert write_width(one) is None and not (one / "width.md").exists()


def test_the_report_shows_how_wide_is_wide_enough(tmp_path):
    from postprocess.report.report import width_section
    assert width_section(tmp_path) == []
    campaign().to_csv(tmp_path / "summary.csv", index=False)
    write_width(tmp_path)
    section = "\n".join(width_section(tmp_path))
    assert "| v_s [m/s] |" in section and "| area fraction [1] |" in section and "## v_s [m/s]" not in section
