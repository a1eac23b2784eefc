"""results/NAME/report.md: the campaign's parameters and versions, its summary table and figures."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from campaigns.grid import Campaign
from postprocess.campaign.ensemble import ensemble
from postprocess.report.movies import movies_section
from postprocess.report.style import CAPTION
from postprocess.report.tables import (YIELDED_NOTE, beyond_law_line, ensemble_section, momentum_section,
                                       scaling_section, yielded_cell)
from protocol.store import atomic_write_text, versions

COLUMNS = ["law", "P0", "u_p", "seed", "status", "v_s", "v_s_err", "v_s_arrival", "dEp_over_W", "dynamic_pressure",
           "N_nc_per_m", "yielded_fraction", "max_overlap_fraction", "momentum_ratio", "c_sound", "c_max", "steps",
           "wall_time_s"]
#: Figures of one run or state (the others plot ensemble means: plotting.CAPTION).
ONE_PACKING = ("fig01", "fig03", "fig04", "fig05")
#: Figures with the front speed's power laws (postprocess.campaign.speed_laws).
SPEED_LAWS = ("fig06", "fig07")


def steps(campaign) -> str:
    """The time step and recording interval of each band of piston speeds, e.g.
    'dt 1e-05 s, recording every 3e-05 s (u_p = 0.8 m/s); dt 3e-06 s, ... (u_p = 10, 70 m/s)'."""
    bands: dict = {}
    for r in campaign.runs:
        step = f"adaptive step (safety {r.impact.dt_safety:g})" if r.impact.dt_safety else f"dt {r.impact.dt:g} s"
        bands.setdefault(f"{step}, recording every {r.impact.record_interval:g} s", set()).add(r.impact.u_p)
    return "; ".join(f"{band} (u_p = {', '.join(f'{u:g}' for u in sorted(us))} m/s)" for band, us in bands.items())


def markdown_table(table: pd.DataFrame) -> str:
    t = table.reindex(columns=COLUMNS)
    unsteady = table.get("front_unsteady", pd.Series(False, index=table.index)).eq(True)  # NaN: no front
    beyond = table.get("beyond_law", pd.Series(False, index=table.index)).eq(True)
    t["P0"] = (t.P0 / 1e3).map("{:.1f}".format)
    lines = ["| " + " | ".join(["law", "P0 (kPa)", "u_p (m/s)", "seed", "status", "v_s (m/s)", "+-", "v_s, arrivals",
                                "dE_p/W", "p_dyn (Pa)", "N_nc/m", "yielded", "max overlap / D", "momentum ratio",
                                "c_sound", "c_max", "steps", "wall (s)"]) + " |",
             "|" + "---|" * len(COLUMNS)]
    for (_, r), flagged, past in zip(t.iterrows(), unsteady, beyond):
        status = r.status + (", front not steady" if flagged else "") + (", **beyond law**" if past else "")
        seed = f"{r.seed:g}" if pd.notna(r.seed) else ""
        numbers = {c: f"{r[c]:.4g}" for c in COLUMNS[5:]}
        numbers["yielded_fraction"] = yielded_cell(r.law, numbers["yielded_fraction"])
        cells = [r.law, r.P0, f"{r.u_p:g}", seed, status, *numbers.values()]
        lines.append("| " + " | ".join(str(c) for c in cells) + " |")
    return "\n".join(lines)


def findings_section(out_dir: Path) -> list[str]:
    """The findings scorecard (findings.md, postprocess/report/findings_md.py), when it has been written."""
    path = out_dir / "findings.md"
    if not path.exists():
        return []
    body = path.read_text().split("\n", 1)[1]  # without its title; its settings' sections one level down
    return ["## The study's findings beside ours (findings.md)", *body.replace("\n## ", "\n### ").splitlines(), ""]


def width_section(out_dir: Path) -> list[str]:
    """How wide is wide enough (width.md, postprocess/report/width_md.py), for a campaign run at several widths."""
    path = out_dir / "width.md"
    if not path.exists():
        return []
    part = path.read_text().split("\n## How wide is wide enough\n", 1)[-1].split("\n## ", 1)[0]
    return ["## The channel's width (width.md: every quantity at every point)", *part.splitlines(), ""]


def write_report(campaign: Campaign, table: pd.DataFrame, figures: list[Path], out_dir: Path) -> Path:
    first = campaign.runs[0]
    v = versions()
    text = [f"# Campaign `{campaign.name}`", "", campaign.description, "",
            f"{len(campaign.runs)} runs from {len(campaign.states)} jammed states. Channel: "
            f"{first.jam.channel.length:g} m x {first.jam.channel.width:g} m, {first.jam.channel.n_granules} "
            f"granules ({first.jam.channel.d_small:g}/{first.jam.channel.d_big:g} m), seed(s) "
            f"{sorted({r.jam.channel.seed for r in campaign.runs})}; {steps(campaign)}.", "",
            f"Versions: YADE {table.yade.iloc[0]}, plugin {v['plugin']}, git {v['git']} "
            f"(states built at git {', '.join(sorted(set(table.git.dropna().astype(str))))}).", "",
            "v_s: speed of the lowest threshold front (0.005 m/s, u_p/160 below u_p = 0.8 m/s), least-squares "
            "fit of its x(t) between 10% of the channel and the far zone; 'v_s, arrivals': the independent "
            "estimate from each bin's arrival time against its position over the same window. A run whose "
            "two estimates differ by more than 1% is marked 'front not steady' (grey rings in the figures). "
            "A run stopped where an overlap passed the law's "
            "range (status beyond-law) is analysed over what it recorded; a run stopped as unstable or "
            "blown-up gives no numbers (summary.csv has every stop reason).", "",
            *beyond_law_line(table)]
    ens = ensemble(table)
    text += ensemble_section(ens) + scaling_section(ens, table) + momentum_section(ens, table)
    text += findings_section(out_dir) + width_section(out_dir)
    text += ["## Every run", "", f"p_dyn: the mean traction on the piston over the second half of the run, its force "
             f"over the jammed channel's width (the width P0 is measured over) times D. {YIELDED_NOTE}", "",
             markdown_table(table), ""]
    for path in figures:
        if path.suffix == ".png":
            caption = [] if path.stem.startswith(ONE_PACKING) else [CAPTION, ""]
            if path.stem.startswith(SPEED_LAWS):
                caption = [f"{CAPTION} Dotted lines: v_s = A x^b through the means, b as in the table of power laws "
                           "(fitted within each packing, or state, and averaged over them), A fitted to the means "
                           "with b fixed.", ""]
            text += [f"## {path.stem}", "", f"![{path.stem}]({path.name})", "", *caption]
    text += movies_section(campaign, out_dir)  # last: links to results/NAME/movies, or how to make them
    out = out_dir / "report.md"
    atomic_write_text(out, "\n".join(text))
    return out
