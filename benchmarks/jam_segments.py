"""The segmented jamming method against the hydrostatic one, as ensembles of the jam's own states
(no YADE): over fills of a channel of several segments, the P0 reached, the stress ratio, the area
fraction and the contacts per granule of each method, compared as benchmarks/jam_methods.py compares
campaign ensembles (mean +- standard error, z, agreement |z| <= 2), with each jam's time.
Writes results/benchmark/jam_segments.{csv,md}.

    python3 -m benchmarks.jam_segments [--width 0.8 --length 4] [--seeds 1,2,3,4,5] [--P0 102e3] [--jobs 2]
"""

from __future__ import annotations

import argparse
import time
from multiprocessing import Pool

import pandas as pd

from benchmarks.jam_methods import Z_AGREE, compare, markdown
from benchmarks.jamming import markdown as table_markdown
from benchmarks.jamming import sized_channel
from contact_law import Material
from protocol.store import WORK, atomic_write_text
from yade_scripts import packing as pk

QUANTITIES = ("P0", "stress_ratio", "area_fraction", "coordination")
METHODS = ("segmented", "hydrostatic")


def one_state(job) -> dict:
    width, length, seed, P0, method = job
    channel = sized_channel(width, length, seed)
    t0 = time.perf_counter()
    _, report = pk.jam(pk.random_fill(channel), Material.brass260(), P0, log=lambda _: None, method=method)
    return {"jam": method, "seed": seed, "P0_target": P0, "n_granules": channel.n_granules,
            "P0": report["P0"], "stress_ratio": report["sigma_yy"] / report["sigma_xx"],
            "area_fraction": report["area_fraction"], "coordination": 2 * report["contacts"] / channel.n_granules,
            "segments": report.get("segments", 1), "evaluations": report["evaluations"],
            "jam_s": time.perf_counter() - t0}


def ensemble_of(states: pd.DataFrame) -> pd.DataFrame:
    """Mean, standard error and count of each quantity per (method, P0), named as the campaigns'."""
    grouped = states.groupby(["jam", "P0_target"])[list(QUANTITIES)]
    out = pd.concat([grouped.mean().add_suffix("_mean"), grouped.sem().add_suffix("_sem"),
                     grouped.count().add_suffix("_n")], axis=1)
    return out.reset_index()


def main(argv=None):
    p = argparse.ArgumentParser(prog="python3 -m benchmarks.jam_segments", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--width", type=float, default=0.8)
    p.add_argument("--length", type=float, default=4.0)
    p.add_argument("--seeds", default="1,2,3,4,5")
    p.add_argument("--P0", type=float, default=102e3)
    p.add_argument("--jobs", type=int, default=2)
    a = p.parse_args(argv)
    jobs = [(a.width, a.length, int(seed), a.P0, method) for seed in a.seeds.split(",") for method in METHODS]
    with Pool(a.jobs) as pool:
        states = pd.DataFrame(pool.map(one_state, jobs, chunksize=1))
    out = WORK / "results" / "benchmark"
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "jam_segments.csv", states.to_csv(index=False))
    table = compare(ensemble_of(states), ["P0_target"], QUANTITIES, methods=METHODS)
    times = states.groupby("jam").jam_s.median()
    text = (f"# Segmented against hydrostatic jamming, {a.width:g} m x {a.length:g} m, "
            f"{states.n_granules.iloc[0]} granules, {states.segments.max()} segments\n\n"
            f"Seeds {a.seeds}, {a.jobs} jobs at a time. Columns: segmented (first), hydrostatic (second); "
            f"agreement |z| <= {Z_AGREE:g}: {int(table.agree.sum())} of {len(table)}.\n\n"
            f"{markdown(table, ['P0_target']).replace('| hydrostatic | isotropic |', '| segmented | hydrostatic |')}\n\n"
            f"Median jam time (s): " + ", ".join(f"{m} {t:.1f}" for m, t in times.items()) + "\n\n"
            f"## Each state\n\n{table_markdown(states)}\n")
    atomic_write_text(out / "jam_segments.md", text)
    print(text)


if __name__ == "__main__":
    main()
