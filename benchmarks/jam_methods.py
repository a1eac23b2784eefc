"""The two jamming methods judged as ensembles: campaigns/jam_methods.toml's states and
impacts, over its fills, method against method. For each (law, P0) the states' P0, stress ratio,
coordination and yielded fraction, and for each (law, P0, u_p) v_s, Delta E_p/W and the dynamic
pressure: the mean and standard error of each method, their difference in units of the combined
standard error z = (hydrostatic - isotropic) / sqrt(sem_h^2 + sem_i^2), and whether |z| <= 2.
A new method reaches other minima, so its states can only be judged this way.
Writes results/NAME/comparison.{csv,md}.

    make campaign CAMPAIGN=jam_methods && python3 -m benchmarks.jam_methods
    make campaign CAMPAIGN=jam_replication && python3 -m benchmarks.jam_methods --campaign jam_replication
"""

from __future__ import annotations

import argparse

import numpy as np
import pandas as pd

from campaigns.grid import load
from postprocess.campaign.ensemble import ensemble
from postprocess.campaign.summary import summarise
from protocol.store import WORK, atomic_write_text

STATE_QUANTITIES = ("P0", "stress_ratio", "coordination", "state_yielded_fraction", "area_fraction")
RUN_QUANTITIES = ("v_s", "dEp_over_W", "dynamic_pressure")
#: Largest |z| called agreement: two combined standard errors.
Z_AGREE = 2.0


def compare(table: pd.DataFrame, by: list[str], quantities, methods=("hydrostatic", "isotropic")) -> pd.DataFrame:
    """One row per group and quantity: each method's mean +- sem (n), the difference and z (the
    first method's columns are named hydrostatic, the second's isotropic)."""
    rows = []
    for key, group in table.groupby(by):
        present = group.set_index("jam")
        if not set(methods) <= set(present.index):
            continue
        h, i = present.loc[methods[0]], present.loc[methods[1]]
        for q in quantities:
            diff = h[f"{q}_mean"] - i[f"{q}_mean"]
            sem = float(np.hypot(h[f"{q}_sem"], i[f"{q}_sem"]))
            if sem > 0:
                z = diff / sem
            else:  # no spread: agreement only if equal (the elastic law dissipates nothing)
                z = 0.0 if diff == 0 else np.inf
            rows.append({**dict(zip(by, key if isinstance(key, tuple) else (key,))), "quantity": q,
                         "hydrostatic": h[f"{q}_mean"], "hydrostatic_sem": h[f"{q}_sem"], "n_h": h[f"{q}_n"],
                         "isotropic": i[f"{q}_mean"], "isotropic_sem": i[f"{q}_sem"], "n_i": i[f"{q}_n"],
                         "difference": diff, "relative": diff / i[f"{q}_mean"] if i[f"{q}_mean"] else 0.0,
                         "z": z, "agree": bool(abs(z) <= Z_AGREE) if np.isfinite(z) else False})
    return pd.DataFrame(rows)


def markdown(table: pd.DataFrame, by: list[str]) -> str:
    head = by + ["quantity", "hydrostatic", "isotropic", "relative", "z", "within 2 sem"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for _, r in table.iterrows():
        cells = [f"{r[k] / 1e3:g} kPa" if k == "P0_target" else (f"{r[k]:g}" if isinstance(r[k], float) else str(r[k]))
                 for k in by]
        cells += [r.quantity, f"{r.hydrostatic:.5g} +- {r.hydrostatic_sem:.2g} ({r.n_h:.0f})",
                  f"{r.isotropic:.5g} +- {r.isotropic_sem:.2g} ({r.n_i:.0f})", f"{r.relative:+.2%}",
                  f"{r.z:+.2f}", "yes" if r.agree else "**no**"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None):
    p = argparse.ArgumentParser(prog="python3 -m benchmarks.jam_methods", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--campaign", default="jam_methods", help="a campaign sweeping jam over both methods")
    campaign = load(p.parse_args(argv).campaign)
    table = ensemble(summarise(campaign))
    states = compare(table[table.u_p == table.u_p.min()], ["law", "P0_target"], STATE_QUANTITIES)
    runs = compare(table, ["law", "P0_target", "u_p"], RUN_QUANTITIES)
    out = WORK / "results" / campaign.name
    atomic_write_text(out / "comparison.csv", pd.concat([states, runs]).to_csv(index=False))
    both = pd.concat([states, runs])
    text = (f"# The hydrostatic and isotropic jamming methods, as ensembles\n\n"
            f"{campaign.description}. Each cell: mean +- standard error (members); z: the difference in "
            f"combined standard errors; agreement: |z| <= {Z_AGREE:g}. {int(both.agree.sum())} of "
            f"{len(both)} comparisons agree.\n\n## The states\n\n{markdown(states, ['law', 'P0_target'])}\n\n"
            f"## The impacts\n\n{markdown(runs, ['law', 'P0_target', 'u_p'])}\n")
    atomic_write_text(out / "comparison.md", text)
    print(text)


if __name__ == "__main__":
    main()
