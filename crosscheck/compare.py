"""Compare two runs of the same impact (YADE and LAMMPS): every quantity of the analysis, and the
piston force and kinetic energy sample by sample."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from postprocess.run.measures import analyse, fit_limits, front_positions, front_thresholds
from postprocess.run.records import RunDirectory
from postprocess.run.fronts import front_speed

#: the quantities of a summary row the cross-check compares (the fronts of every threshold too)
QUANTITIES = ("v_s", "v_s_arrival", "W", "dEp_over_W", "dynamic_pressure", "N_nc", "N_nc_per_m",
              "yielded_fraction", "max_overlap_fraction", "balance_error")
#: quantities that are themselves relative errors: compared by their difference, LAMMPS - YADE
ABSOLUTE = ("balance_error",)


def rms_relative(a, b):
    """RMS of a - b over the mean of |a| (both on the same samples)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.sqrt(np.mean((a - b) ** 2)) / np.mean(np.abs(a)))


def series_quantities(run: RunDirectory) -> dict:
    """What the summary row leaves out: the kinetic energy and E_p at the end, and the mean of the
    sampled piston force behind the front (the second half of the run)."""
    s = run.series
    late = s["t"] >= 0.5 * s["t"][-1]
    return {"KE_end": float(s["KE"][-1]), "E_p_end": float(s["E_p"][-1]), "F_piston_mean": float(np.mean(s["F_piston"][late]))}


def quantities(directory: Path) -> dict:
    """The compared quantities of one run: QUANTITIES, v_front@ and v_arrival@ of every threshold,
    and series_quantities."""
    row = analyse(directory)
    fronts = [k for k in row if k.startswith(("v_front@", "v_arrival@"))]
    return {**{k: row.get(k, np.nan) for k in (*fronts, *QUANTITIES)}, **series_quantities(RunDirectory(directory))}


def compare_quantities(yade_dir: Path, lammps_dir: Path) -> list[dict]:
    """One row per quantity: its value in each engine and LAMMPS's relative difference (for
    ABSOLUTE, the difference itself)."""
    ya, lm = quantities(yade_dir), quantities(lammps_dir)
    rows = []
    for name, y in ya.items():
        y, l = (np.nan if v is None else float(v) for v in (y, lm.get(name)))
        if name in ABSOLUTE:
            diff = l - y
        else:
            diff = l / y - 1 if y != 0 else (0.0 if l == 0 else np.nan)
        rows.append({"quantity": name, "yade": y, "lammps": l, "rel_diff": diff})
    return rows


def compare(yade_dir: Path, lammps_dir: Path) -> dict:
    ya, lm = RunDirectory(Path(yade_dir)), RunDirectory(Path(lammps_dir))
    n = min(len(ya.series["t"]), len(lm.series["t"]))
    t = ya.series["t"][:n]
    if not np.allclose(t, lm.series["t"][:n], rtol=0, atol=1e-12):
        raise ValueError("the two runs were not recorded at the same times")
    lo, hi = fit_limits(ya)
    out = {"u_p": ya.u_p, "records": n}
    for j, threshold in enumerate(front_thresholds(ya)):
        vy = front_speed(t, front_positions(ya)[:n, j], lo, hi)
        vl = front_speed(t, front_positions(lm)[:n, j], lo, hi)
        out[f"v_yade@{threshold:g}"] = vy.speed
        out[f"v_lammps@{threshold:g}"] = vl.speed
        out[f"v_rel_diff@{threshold:g}"] = vl.speed / vy.speed - 1
    late = t > 0.1 * t[-1]  # past the first contacts with the piston
    Fy, Fl = ya.series["F_piston"][:n], lm.series["F_piston"][:n]
    out["F_piston_rms_rel"] = rms_relative(Fy[late], Fl[late])
    first_half = late & (t <= 0.5 * t[-1])
    out["F_piston_rms_rel_first_half"] = rms_relative(Fy[first_half], Fl[first_half])
    out["F_piston_mean_rel_diff"] = float(np.mean(Fl[late]) / np.mean(Fy[late]) - 1)
    # round-off differences grow in a many-body system: when do the two force histories part?
    apart = np.flatnonzero(late & (np.abs(Fl - Fy) > 0.01 * np.mean(np.abs(Fy[late]))))
    out["divergence_time"] = float(t[apart[0]]) if len(apart) else float("nan")
    out["KE_rms_rel"] = rms_relative(ya.series["KE"][:n][late], lm.series["KE"][:n][late])
    out["W_rel_diff"] = float(lm.series["W"][n - 1] / ya.series["W"][n - 1] - 1)
    out["yade_steps_per_s"] = ya.summary.get("steps_per_s")
    out["lammps_steps_per_s"] = lm.summary.get("steps_per_s")
    return out
