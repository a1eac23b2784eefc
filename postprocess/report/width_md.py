"""results/NAME/width.md and width.csv: a campaign run at several channel widths, every quantity
compared across them (postprocess/campaign/width.py), and how wide is wide enough for each.

    write_width(results_dir) -> results_dir/width.md (None when no point was run at two widths)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from postprocess.campaign import width
from protocol.store import atomic_write_text


def header(table: pd.DataFrame) -> list[str]:
    n = table[["n_narrow", "n_wide"]].to_numpy()
    packings = f"{n.min():.0f}" if n.min() == n.max() else f"{n.min():.0f} to {n.max():.0f}"
    chance = table["chance"].dropna()
    return [f"Every quantity of the summary that a reader compares across channel widths, at every grid point "
            f"(law, P0, u_p; the states' own quantities per state, which serves every u_p), each width against "
            f"the narrowest and against half its own width. Means over {packings} packings; a "
            f"difference is the wide channel's mean minus the narrow one's, ± its standard error hypot(sem_narrow, "
            f"sem_wide) (the widths are different packings, so the errors are independent), z = difference / "
            f"error. A point is beyond the scatter when |z| > {width.SIGMAS:g}. Some points are beyond by chance "
            f"alone: each with the chance of Welch's t beyond {width.SIGMAS:g} (here {chance.min():.1%} to "
            f"{chance.max():.1%}, not the normal law's {width.CHANCE:.1%}). A widening changes a quantity when at least as many of its points beyond the scatter "
            f"would happen by chance less than {width.CHANCE:.2%} of the time (the chance of one normal difference "
            f"beyond {width.SIGMAS:g} errors). Extensive quantities are per metre of the jammed width w.", ""]


def pair_label(a: float, b: float) -> str:
    return f"{b:g} vs {a:g} m"


def answer(row) -> str:
    if np.isfinite(row["from"]):
        return f"{row['from']:g} m" + (f" (widest compared: {row['widest']:g} m)")
    return f"not reached (widest compared: {row['widest']:g} m)"


def summary_table(verdicts: pd.DataFrame, enough: pd.DataFrame) -> list[str]:
    """One line per quantity: each pair's points beyond the scatter against those expected by chance,
    whether it changes the quantity, and the width that is wide enough."""
    pairs = list(dict.fromkeys(zip(verdicts["narrow"], verdicts["wide"])))
    lines = ["| quantity | " + " | ".join(f"{pair_label(a, b)}: beyond / points (chance alone), change"
                                          for a, b in pairs) + " | wide enough from |",
             "|" + "---|" * (len(pairs) + 2)]
    answers = dict(zip(enough["quantity"], enough.apply(answer, axis=1))) if not enough.empty else {}
    for name, g in verdicts.groupby("quantity", sort=False):
        cells = []
        for a, b in pairs:
            v = g[(g["narrow"] == a) & (g["wide"] == b)]
            if v.empty or not v["points"].iloc[0]:
                cells.append("-")
                continue
            v = v.iloc[0]
            cells.append(f"{v['beyond']}/{v['points']} ({v['expected']:.1f}), "
                         f"{'**changed**' if v['changed'] else 'within scatter'}, "
                         f"{v['relative_min']:+.1%} to {v['relative_max']:+.1%}")
        lines.append(f"| {name} [{g['unit'].iloc[0]}] | " + " | ".join(cells) + f" | {answers.get(name, '-')} |")
    return lines


def plus_minus(x: float, err: float, scale: float | None = None, sign: str = "") -> str:
    """'x ± err', err to two significant digits and x to the same decimal place, both over the
    power of ten `scale` (default: x's own when |x| >= 1e5 or < 1e-3) as '(x ± err)e+08'; 'x' to 4
    digits without an error."""
    if not np.isfinite(x):
        return "-"
    if scale is None:
        scale = 10.0 ** np.floor(np.log10(abs(x))) if x != 0 and not 1e-3 <= abs(x) < 1e5 else 1.0
    if not (np.isfinite(err) and err > 0):
        text = f"{x / scale:{sign}.4g}"
        return text if scale == 1 else f"{text}e{int(np.log10(scale)):+03d}"
    decimals = max(0, 1 - int(np.floor(np.log10(err / scale))))
    text = f"{x / scale:{sign}.{decimals}f} ± {err / scale:.{decimals}f}"
    return text if scale == 1 else f"({text})e{int(np.log10(scale)):+03d}"


def mean_cell(mean: float, sem: float, n: int) -> str:
    return f"{plus_minus(mean, sem)} ({n})"


def difference_cell(r) -> str:
    """The difference ± its error on the narrow mean's scale, the relative difference and z (bold beyond)."""
    scale = 10.0 ** np.floor(np.log10(abs(r["mean_narrow"]))) if r["mean_narrow"] != 0 \
        and not 1e-3 <= abs(r["mean_narrow"]) < 1e5 else 1.0
    text = f"{plus_minus(r['difference'], r['se'], scale, '+')} ({r['relative']:+.1%})"
    if not np.isfinite(r["se"]):
        return f"{text}, no error"
    mark = "**" if r["beyond"] else ""
    return f"{text}, {mark}z = {r['z']:+.1f}{mark}"


def quantity_table(g: pd.DataFrame) -> list[str]:
    """One line per grid point: each width's mean ± sem (n), each pair's difference ± error and z."""
    pairs = list(dict.fromkeys(zip(g["narrow"], g["wide"])))
    widths = sorted(set(g["narrow"]) | set(g["wide"]))
    state = g["kind"].iloc[0] == "state"
    head = ["law", "P0 (kPa)"] + ([] if state else ["u_p (m/s)"]) + [f"{w:g} m" for w in widths] \
        + [pair_label(a, b) for a, b in pairs]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for _, at in g.groupby(["law", "P0_target", "u_p", "group"], sort=True, dropna=False):
        first = at.iloc[0]
        means = {}
        for _, r in at.iterrows():
            means[r["narrow"]] = mean_cell(r["mean_narrow"], r["sem_narrow"], r["n_narrow"])
            means[r["wide"]] = mean_cell(r["mean_wide"], r["sem_wide"], r["n_wide"])
        diffs = {(r["narrow"], r["wide"]): difference_cell(r) for _, r in at.iterrows()}
        cells = [first["law"], f"{first['P0_target'] / 1e3:g}"] + ([] if state else [f"{first['u_p']:g}"])
        cells += [means.get(w, "-") for w in widths] + [diffs.get(p, "-") for p in pairs]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def width_markdown(table: pd.DataFrame, campaign: str) -> str:
    verdicts = width.verdicts(table)
    enough = width.wide_enough(verdicts)
    lines = [f"# The channel's width: {campaign}", "", *header(table), "## How wide is wide enough", "",
             "Wide enough from: the narrowest width from which every doubling leaves the quantity within its "
             "scatter; 'not reached' where the widest doubling still changes it. Beyond / points: the points "
             "beyond the scatter, of those judged; in brackets, the number expected by chance alone; then the "
             "range of the relative differences.", "", *summary_table(verdicts, enough), ""]
    words = {q.name: q for q in width.QUANTITIES}
    for name, g in table.groupby("quantity", sort=False):
        q = words[name]
        per = "per state" if q.kind == "state" else "per grid point"
        lines += [f"## {name} [{q.unit}]: {q.words}", "", f"Means ± sem (packings), {per}; differences wide - narrow.",
                  "", *quantity_table(g), ""]
    return "\n".join(lines)


def write_width(results_dir) -> Path | None:
    """results_dir/width.csv (every comparison) and width.md from results_dir/summary.csv; None, and
    nothing written, when the campaign ran no point at two widths."""
    results_dir = Path(results_dir)
    summary = pd.read_csv(results_dir / "summary.csv")
    if "width" not in summary or summary["width"].nunique() < 2:
        return None
    table = width.comparisons(summary)
    if table.empty:
        return None
    atomic_write_text(results_dir / "width.csv", table.to_csv(index=False))
    path = results_dir / "width.md"
    atomic_write_text(path, width_markdown(table, results_dir.name))
    return path
