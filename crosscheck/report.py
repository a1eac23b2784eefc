"""The cross-check's report: the overlaid histories of both engines and the tables of every
quantity (results/crosscheck/report.md)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from postprocess.run.measures import front_positions  # noqa: E402
from postprocess.run.records import RunDirectory  # noqa: E402
from protocol.store import atomic_path, atomic_write_text  # noqa: E402

#: the quantities of the summary table, in its order (every quantity is in the full table)
HEADLINE = ("v_s", "v_s_arrival", "W", "dEp_over_W", "KE_end", "F_piston_mean", "dynamic_pressure", "N_nc",
            "yielded_fraction")


def overlay(pairs, out: Path):
    """The piston force and two fronts of every case, YADE solid and LAMMPS dashed."""
    fig, axes = plt.subplots(len(pairs), 2, figsize=(10, 2.6 * len(pairs)), squeeze=False)
    for row, (ydir, ldir) in zip(axes, pairs):
        ya, lm = RunDirectory(ydir), RunDirectory(ldir)
        title = f"{ya.params['law']}, P0 = {ya.params['state']['P0'] / 1e3:g} kPa, u_p = {ya.u_p:g} m/s"
        for run, name, ls in ((ya, "YADE", "-"), (lm, "LAMMPS", "--")):
            s, fronts = run.series, front_positions(run)
            row[0].plot(s["t"] * 1e3, s["F_piston"] / 1e3, ls, lw=0.8, label=name)
            row[1].plot(s["t"] * 1e3, fronts[:, 0], ls, label=f"{name}, lowest threshold")
            row[1].plot(s["t"] * 1e3, fronts[:, -1], ls, label=f"{name}, u_p/2")
        row[0].set(xlabel="t (ms)", ylabel="piston force (kN)", title=title)
        row[1].set(xlabel="t (ms)", ylabel="front x (m)", title=title)
        row[0].legend(fontsize=7)
        row[1].legend(fontsize=7)
    fig.tight_layout()
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=100, format="png")
    plt.close(fig)


def percent(x) -> str:
    """A relative difference: in % from 1e-5 up, else in powers of ten (round-off)."""
    if x != x:
        return "—"
    return f"{x:+.3%}" if abs(x) >= 1e-5 else f"{x:+.1e}"


def summary_table(table: pd.DataFrame) -> list[str]:
    """One row per case, the relative difference of each headline quantity (LAMMPS over YADE - 1)."""
    lines = ["| law | P0 (kPa) | u_p (m/s) | " + " | ".join(HEADLINE) + " | largest, any quantity |",
             "|---|---|---|" + "---|" * (len(HEADLINE) + 1)]
    for (law, P0, u_p), group in table.groupby(["law", "P0", "u_p"], sort=False):
        diffs = group.set_index("quantity")["rel_diff"]
        worst = diffs.abs().idxmax() if diffs.notna().any() else None
        cells = [percent(diffs.get(q, float("nan"))) for q in HEADLINE]
        lines.append(f"| {law} | {P0 / 1e3:g} | {u_p:g} | " + " | ".join(cells)
                     + f" | {percent(diffs[worst]) if worst else '—'} ({worst}) |")
    return lines


def full_table(table: pd.DataFrame) -> list[str]:
    lines = ["| law | P0 (kPa) | u_p (m/s) | dt (s) | quantity | YADE | LAMMPS | rel. diff |", "|---|---|---|---|---|---|---|---|"]
    for r in table.itertuples():
        lines.append(f"| {r.law} | {r.P0 / 1e3:g} | {r.u_p:g} | {r.dt:g} | {r.quantity} | {r.yade:.6g} | "
                     f"{r.lammps:.6g} | {percent(r.rel_diff)} |")
    return lines


def write_report(out: Path, table, dt_table, comparisons, hertz: dict, lammps_version: str):
    lines = ["# Cross-check: YADE against LAMMPS, both laws", "",
             f"Each case starts from the project's jammed state (seed 1) in both engines; LAMMPS: {lammps_version}, "
             "with Brake's law as the `brake` granular sub-model of contact_law/lammps/ (the state's contact "
             "histories handed over by fix brake/contacts). Relative difference: LAMMPS / YADE - 1; for "
             "balance_error, itself relative, LAMMPS - YADE.", "",
             "## Headline quantities", "", *summary_table(table), ""]
    lines += ["## Sample by sample", "", "| law | P0 (kPa) | u_p (m/s) | piston force RMS diff / mean | "
              "first half | KE RMS diff / mean | histories part at (ms) | YADE steps/s | LAMMPS steps/s |",
              "|---|---|---|---|---|---|---|---|---|"]
    for c in comparisons:
        lines.append(f"| {c['law']} | {c['P0'] / 1e3:g} | {c['u_p']:g} | {c['F_piston_rms_rel']:.2%} | "
                     f"{c['F_piston_rms_rel_first_half']:.2%} | {c['KE_rms_rel']:.2%} | {c['divergence_time'] * 1e3:.2f} | "
                     f"{c['yade_steps_per_s']:.0f} | {c['lammps_steps_per_s']:.0f} |")
    lines += ["", "The engines start from the same positions and integrate the same forces; round-off "
              "differences, amplified by the many-body dynamics, make the instantaneous piston forces part "
              "at the time in the table, while the means, the work and the front speeds stay together.", ""]
    if len(dt_table):
        lines += ["## The step where the engines differ by more than 0.1%", "",
                  "The same cases with dt halved (dt_study.csv has every quantity); the headline quantities:", "",
                  *full_table(dt_table[dt_table["quantity"].isin(HEADLINE)]), ""]
    lines += ["## Every quantity", "", *full_table(table), "",
              f"Plugin (elastic) against Ip2_FrictMat_FrictMat_MindlinPhys, frictionless, on the jammed state: "
              f"{hertz['common']} contacts, largest relative difference of the normal force "
              f"{hertz['max_rel_diff_granules']:.1e} between granules and {hertz['max_rel_diff_walls']:.1e} at walls "
              f"(YADE's box walls have R = 1e8 R_granule there, so R* = R (1 - 1e-8)).", "", "![overlay](overlay.png)", ""]
    atomic_write_text(out / "report.md", "\n".join(lines))
