"""The accuracy study's bookkeeping (benchmarks/accuracy.py): what counts as the reference, how a
run is named, the quantities taken at a common time, and the choice of the default step; and the
reports of the cost benchmarks (benchmarks/campaign_cost.py, benchmarks/scaling.py)."""

import json

import numpy as np
import pandas as pd
import pytest

from benchmarks.accuracy import TOLERANCE, at_time, choose, variant
from conftest import synthetic_run_dir
from postprocess.run.records import RunDirectory
from protocol.params import Channel

STRESS_DEPTH = Channel().stress_depth


def synthetic_run(tmp_path, width=0.4):
    """A run whose piston force rises linearly, F = 1e6 t, with E_p = W / 2 and an exact balance."""
    t = np.linspace(0, 1e-3, 101)
    u_p = 10.0
    W = 1e6 * t**2 / 2 * u_p
    KE, U, E_p = 0.3 * W, 0.2 * W + 5.0, 0.5 * W
    return RunDirectory(synthetic_run_dir(tmp_path, width, u_p, t=t, W=W, KE=KE, U=U, E_p=E_p, F_piston=1e6 * t))


def test_quantities_at_a_common_time_are_the_closed_forms(tmp_path):
    run = synthetic_run(tmp_path)
    q = at_time(run, 5e-4)
    assert q["dEp_over_W"] == pytest.approx(0.5, rel=1e-9)
    assert q["balance"] == pytest.approx(0.0, abs=1e-9)
    # time average of F = 1e6 t over [2.5e-4, 5e-4], from W: 3.75e2 N, over w D
    assert q["p_dyn"] == pytest.approx(375.0 / (0.4 * STRESS_DEPTH), rel=1e-9)


def row(**changes):
    base = dict(P0_target=102e3, dt_safety=0.0, record_interval=1e-5, free_rotations=False, seed=1, width=0.4,
                length=4.0)
    return pd.Series({**base, **changes})


def test_variants_are_named_by_what_they_change():
    assert variant(row()) == "time step"
    assert variant(row(dt_safety=0.5)) == "adaptive, safety 0.5"
    assert variant(row(width=0.8)) == "width 0.8 m"
    assert variant(row(record_interval=1e-4, free_rotations=True)) == "recording every 0.0001 s, free rotations"
    assert variant(row(P0_target=350e3)) == "P0 = 350 kPa"


def test_the_default_is_the_largest_step_below_which_every_step_is_within_tolerance():
    rows = [  # law, u_p, dt, status, largest error, whether the reference measured a front
        ("hertz", 1.0, 1e-7, "ok", 0.0, True), ("brake", 1.0, 1e-7, "ok", 0.0, True),
        ("hertz", 1.0, 1e-6, "ok", 0.004, True), ("brake", 1.0, 1e-6, "beyond-law", 0.009, True),
        ("hertz", 1.0, 2e-6, "ok", 0.002, True), ("brake", 1.0, 2e-6, "ok", 1.5 * TOLERANCE, True),
        ("hertz", 1.0, 5e-6, "ok", 0.001, True), ("brake", 1.0, 5e-6, "ok", 0.001, True),  # too late
        # a reference stopped before measuring: only failures count
        ("hertz", 150.0, 1e-7, "beyond-law", 0.0, False), ("hertz", 150.0, 1e-6, "beyond-law", 0.5, False),
        ("hertz", 150.0, 2e-6, "blown-up", np.nan, False),
    ]
    errors = pd.DataFrame(rows, columns=["law", "u_p", "dt", "status", "err_max", "measurable"])
    chosen, worst = choose(errors.assign(variant="time step", wall_time_s=1.0))
    assert chosen == {1.0: 1e-6, 150.0: 1e-6}
    assert list(worst.failed) == [0, 0, 1, 0]
    assert worst.err_max.iloc[2] == 1.5 * TOLERANCE  # the worst over the u_p that measured a front


def test_campaigns_use_one_setting_per_speed_that_shrinks_as_collisions_shorten():
    from benchmarks.accuracy import campaign_settings
    paper, default = campaign_settings("paper"), campaign_settings("default")
    speeds = sorted(paper)
    steps = [paper[u][0] for u in speeds]
    assert all(a >= b for a, b in zip(steps, steps[1:]))  # the Hertz contact time falls as u_p^(-1/5)
    assert all(default[u] == paper[u] for u in default)  # the default campaign is a subset of the paper's
    assert all(rec >= dt for dt, rec in paper.values())


def test_runs_at_the_campaigns_settings_are_picked_at_every_pressure():
    from benchmarks.accuracy import at_settings
    errors = pd.DataFrame([
        (102e3, 4.0, 1e-5, 3e-5, "recording every 3e-05 s"), (350e3, 4.0, 1e-5, 3e-5, "P0 = 350 kPa, recording every 3e-05 s"),
        (102e3, 4.0, 1e-5, 1e-5, "time step"), (102e3, 4.0, 1e-5, 3e-5, "seed 2"),
        (102e3, 0.8, 1e-5, 3e-5, "recording every 3e-05 s"), (102e3, 70.0, 1e-5, 3e-5, "recording every 3e-05 s")],
        columns=["P0", "u_p", "dt", "record_interval", "variant"]).assign(dt_safety=0.0)
    picked = at_settings(errors, {4.0: (1e-5, 3e-5), 70.0: (3e-6, 3e-5)})
    assert list(picked.index) == [0, 1, 4]  # 0.8 m/s takes the band of 4 m/s; 70 m/s wants 3e-6 s


def test_the_campaign_cost_table_names_both_settings_and_the_largest_errors():
    """benchmarks/campaign_cost.py's report, from a table of two runs (its table once failed on
    the study's setting, whose constants a local name had hidden)."""
    from benchmarks.campaign_cost import markdown
    from protocol import study
    from protocol.params import ImpactParams
    table = pd.DataFrame([
        dict(law="brake", P0=102e3, u_p=10.0, status="ok", study_status="ok", wall_s=0.5, study_wall_s=3.0,
             err_v_s=0.0012, err_dEp_over_W=0.0025, err_p_dyn=0.004, err_balance=1e-4),
        dict(law="hertz", P0=50e3, u_p=0.8, status="ok", study_status="ok", wall_s=0.4, study_wall_s=2.5,
             err_v_s=0.0023, err_dEp_over_W=np.nan, err_p_dyn=0.0277, err_balance=3e-4)])
    text = markdown("default", table, ImpactParams(u_p=10.0, dt=2e-6, record_interval=3e-5), 57.0,
                    {"campaign": 33.0, "study": 228.0}, 18, 2)
    assert f"| study | {study.DT:g} | {study.RECORD_INTERVAL:g} | 228 |" in text
    assert "| campaign | 2e-06 | 3e-05 | 33 |" in text
    assert "**6.9x**" in text  # 228 / 33
    assert "v_s 0.23%, dEp_over_W 0.25%, p_dyn 2.77%, balance 0.03%" in text
    assert "| hertz | 50 | 0.8 | ok | 0.4 | 2.5 | 0.23% |  | 2.77% | 0.03% |" in text  # no E_p for Hertz
    assert "Jammed states (18), built once for both: 57 s." in text


def scaling_table():
    """A scaling benchmark's table of five channels: a step cost flat per granule on arrays and as
    N^0.4 per granule on YADE's engines, jams of the base channel and two of each shape costing
    8 s x (N / 1375)^1.5 wider and ^1.25 longer, their minimisations half of it, in 25,000 x
    (N / 1375)^0.5 and ^0.25 energy evaluations (so each costs in proportion to N)."""
    rows = []
    for shape, sizes, b_jam in (("both", (1375,), 1.5), ("wider", (2750, 5500), 1.5), ("longer", (2750, 5500), 1.25)):
        for n in sizes:
            jam = 8.0 * (n / 1375) ** b_jam
            rows.append({"shape": shape, "width": 0.4 * (n / 1375 if shape == "wider" else 1), "length": 4.0,
                         "granules": n, "state": "jammed", "contacts": 2 * n, "jam_s": jam, "jam_rss_mb": 250.0,
                         "minimisation_s": jam / 2, "evaluations": round(25000 * (n / 1375) ** (b_jam - 1)),
                         "spread": 0.1, "spread_yade": 0.1, "spread_no_prefetch": 0.1,
                         "cpu_us_per_granule_step": 0.05, "cpu_us_per_granule_step_yade": 0.2 * (n / 1375) ** 0.4,
                         "cpu_us_per_granule_step_no_prefetch": 0.3, "us_per_granule_step": 0.05, "rebuilds": 2,
                         "rss_mb": 160.0, "rss_mb_yade": 160.0,
                         "engine_share": {"InteractionLoop": 0.75, "SphereNewtonIntegrator": 0.25}})
    return pd.DataFrame(rows)


def test_the_scaling_report_gives_the_exponents_of_step_and_jam_and_redraws_from_its_csv(tmp_path, monkeypatch):
    """benchmarks/scaling.py: b of the step cost (1 flat, 1.4 for N^0.4 per granule) and of the
    jam (1.5 and 1.25, the minimisation's the same, split into its evaluations' 0.5 and 0.25 and
    their cost's 1) recovered from a table that has them, and none of the evaluations from a table
    of before they were recorded; the csv it writes (the engines' shares as JSON) redraws to the
    same report."""
    import argparse

    from benchmarks import scaling
    table = scaling_table()
    assert scaling.exponent(table, "wider", "cpu_us_per_granule_step") == pytest.approx(1.0)
    assert scaling.exponent(table, "longer", "cpu_us_per_granule_step_yade") == pytest.approx(1.4)
    assert scaling.jam_exponent(table, "wider") == pytest.approx(1.5)
    assert scaling.jam_exponent(table, "longer", "minimisation_s") == pytest.approx(1.25)
    text = scaling.markdown(table, argparse.Namespace(repeats=3))
    assert "| wider | 1375, 2750, 5500 | 1.50 | 1.50 | 0.50 | 1.00 |" in text
    assert "| longer | 1375, 2750, 5500 | 1.25 | 1.25 | 0.25 | 1.00 |" in text
    assert "| 250 | 25,000 (116) |" in text  # the base channel: 4 s / 25,000 / 1,375 granules
    older = table.drop(columns="evaluations")
    assert scaling.jam_exponent(older, "wider", "evaluations") is None
    assert "| longer | 1375, 2750, 5500 | 1.25 | 1.25 |  |  |" in scaling.markdown(older, argparse.Namespace(repeats=3))
    assert "InteractionLoop 75%, SphereNewtonIntegrator 25%" in text
    monkeypatch.setattr(scaling, "WORK", tmp_path)
    (tmp_path / "given.csv").write_text(table.assign(engine_share=table.engine_share.map(json.dumps)).to_csv(index=False))
    scaling.main(["--from-csv", str(tmp_path / "given.csv")])
    assert (tmp_path / "results" / "benchmark" / "scaling.md").read_text() == text
    assert (tmp_path / "results" / "benchmark" / "scaling.png").stat().st_size > 10_000
