"""Every run of a campaign -> results/NAME/summary.csv (one row per run, with the bounds of its state)
and results/NAME/ensemble.csv (one row per grid point over the campaign's seeds, postprocess.campaign.ensemble)."""

from __future__ import annotations

import json
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

from campaigns.grid import Campaign
from contact_law import Pair
from postprocess.run.measures import analyse
from postprocess.run.records import jammed_size
from postprocess.run.bounds import chain_speed_1d, k_max, network_speeds
from postprocess.campaign.ensemble import asked_per_point, ensemble, point_of
from postprocess.campaign.momentum import packing_density, with_momentum_ratios
from protocol.store import WORK, atomic_write_text, recorded_material, run_is_done
from protocol.study import OVERLAP_LIMIT


def state_rows(campaign: Campaign, states_dir: Path) -> dict:
    """One row per state: its packing and the bounds of its contact network, from the state's
    own material (the one its manifest records)."""
    out = {}
    for key, run in campaign.states.items():
        directory = states_dir / key
        manifest = json.loads((directory / "manifest.json").read_text())
        material = recorded_material(manifest.get("material"))
        network = np.load(directory / "network.npz")
        c_sound, c_max = network_speeds(network, material)
        report = manifest["report"]
        length, width = jammed_size(directory)  # the area P0 is measured over, and the runs' p_dyn
        mass = float(np.sum(network["mass"]))
        # the state the impact starts from: a Brake state's contacts after the switch (docs/model.md section 3)
        final = report["brake"] if manifest["params"]["law"] == "brake" else report["elastic"]
        d_big = manifest["params"]["channel"]["d_big"]
        big_pair = Pair.of(material, d_big / 2, d_big / 2)
        out[key] = {"state": key, "jam": manifest["params"].get("method", run.jam.method),
                    "material": manifest["params"].get("material", run.jam.material),
                    "seed": manifest["params"]["channel"].get("seed"), "channel_length": length,
                    "channel_width": width, "granule_mass": mass, "rho_0": packing_density(mass, length, width, d_big),
                    "c_sound": c_sound, "c_max": c_max,
                    "v_max_1d": chain_speed_1d(k_max(big_pair), d_big, material.density),
                    "over_yield_fraction": final["over_yield_fraction"],
                    # the prediction of the elastic state (F > F_y), the same for both laws' states
                    "elastic_over_yield_fraction": report["elastic"]["over_yield_fraction"],
                    "state_yielded_fraction": final["yielded_fraction"],
                    "stress_ratio": report["stress_ratio"], "area_fraction": report["area_fraction"],
                    "coordination": final["coordination"],
                    "yade": manifest["versions"]["yade"], "git": manifest["versions"]["git"]}
    return out


def summarise(campaign: Campaign, runs_dir: Path = WORK / "runs", states_dir: Path = WORK / "states",
              out_dir: Path | None = None, jobs: int = 1) -> pd.DataFrame:
    """summary.csv and ensemble.csv of the campaign's runs (each measured alone, over `jobs` processes)."""
    out_dir = out_dir or WORK / "results" / campaign.name
    states = state_rows(campaign, states_dir)
    asked = asked_per_point(run.key for run in campaign.runs)
    for run in campaign.runs:
        if not run_is_done(runs_dir / run.key, run.request()):
            raise FileNotFoundError(f"run {run.key} is not done with this campaign's parameters and code "
                                    f"(no summary.json, or one made by other options or code): run the campaign")
    measured = analysed([runs_dir / run.key for run in campaign.runs], jobs)
    rows = [{**m, **states[run.state_key], "point": point_of(run.key), "n_asked": asked[point_of(run.key)]}
            for run, m in zip(campaign.runs, measured)]
    table = per_run_checks(pd.DataFrame(rows))
    out_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out_dir / "summary.csv", table.to_csv(index=False))
    atomic_write_text(out_dir / "ensemble.csv", ensemble(table).to_csv(index=False))
    return table


def analysed(directories: list[Path], jobs: int) -> list[dict]:
    """analyse() of each run directory, in order, over `jobs` processes: each run is read and
    measured on its own, so the rows are the same however many there are."""
    if jobs <= 1 or len(directories) < 2:
        return [analyse(d) for d in directories]
    with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("fork")) as pool:
        return list(pool.map(analyse, directories, chunksize=max(1, len(directories) // (8 * jobs))))


def per_run_checks(table: pd.DataFrame) -> pd.DataFrame:
    """The columns computed from a run's row: beyond_law (its largest overlap passed a quarter of
    the contact's diameter, the law's range, docs/model.md section 2.6, whatever its status: a campaign may raise the
    overlap limit past it) and the momentum-balance ratios (postprocess.campaign.momentum), and p_dyn / P0."""
    table = table.copy()
    overlap = table["max_overlap_fraction"] if "max_overlap_fraction" in table else pd.Series(np.nan, index=table.index)
    table["beyond_law"] = overlap.astype(float) > OVERLAP_LIMIT
    if "dynamic_pressure" in table:
        table["p_dyn_over_P0"] = table["dynamic_pressure"] / table["P0"]
    return with_momentum_ratios(table)
