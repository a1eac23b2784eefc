"""Every run of a campaign -> results/NAME/summary.csv (one row per run, with the bounds of its state)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from campaigns.grid import Campaign
from contact_law import Material, Pair
from postprocess.analysis import analyse
from postprocess.bounds import chain_speed_1d, k_max, network_speeds
from yade_scripts.params import run_is_done
from yade_scripts.provenance import WORK, atomic_write_text


def state_rows(campaign: Campaign, states_dir: Path) -> dict:
    material = Material.brass260()
    out = {}
    for key in campaign.states:
        directory = states_dir / key
        manifest = json.loads((directory / "manifest.json").read_text())
        c_sound, c_max = network_speeds(np.load(directory / "network.npz"), material)
        report = manifest["report"]
        # the state the impact starts from: a Brake state's contacts after the switch (SPEC 3)
        final = report["brake"] if manifest["params"]["law"] == "brake" else report["elastic"]
        d_big = manifest["params"]["channel"]["d_big"]
        big_pair = Pair.of(material, d_big / 2, d_big / 2)
        out[key] = {"state": key, "c_sound": c_sound, "c_max": c_max,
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
              out_dir: Path | None = None) -> pd.DataFrame:
    out_dir = out_dir or WORK / "results" / campaign.name
    states = state_rows(campaign, states_dir)
    rows = []
    for run in campaign.runs:
        directory = runs_dir / run.key
        if not run_is_done(directory, run.request()):
            raise FileNotFoundError(f"run {run.key} is not done with this campaign's parameters and code "
                                    f"(no summary.json, or one made by other options or code): run the campaign")
        rows.append({**analyse(directory), **states[run.state_key]})
    table = pd.DataFrame(rows)
    out_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out_dir / "summary.csv", table.to_csv(index=False))
    return table
