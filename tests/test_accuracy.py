"""The accuracy study's bookkeeping (benchmarks/accuracy.py): what counts as the reference, how a
run is named, the quantities taken at a common time, and the choice of the default step."""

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
