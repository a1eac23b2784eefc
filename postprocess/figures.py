"""The study's figures (SPEC section 5) from a campaign's summary table and recorded series.

Each figure is drawn from whatever the campaign holds; a panel whose runs are missing says so
instead of failing. PNG and PDF into results/NAME/.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402

from postprocess.analysis import RunData  # noqa: E402
from yade_scripts.rules import UNUSABLE  # noqa: E402
from postprocess.fronts import profile  # noqa: E402

LAW_STYLE = {"hertz": dict(marker="o", ls="-"), "brake": dict(marker="s", ls="--")}
LAW_NAME = {"hertz": "elastic (Hertz)", "brake": "elastoplastic (Brake)"}


def save(fig, out_dir: Path, name: str) -> list[Path]:
    paths = []
    for ext in ("png", "pdf"):
        path = out_dir / f"{name}.{ext}"
        fig.savefig(path, dpi=130, bbox_inches="tight")
        paths.append(path)
    plt.close(fig)
    return paths


def missing(ax, what):
    ax.text(0.5, 0.5, f"not in this campaign:\n{what}", ha="center", va="center", transform=ax.transAxes)


def usable(table):
    """The rows of runs whose numbers mean something (not unstable or blown-up)."""
    return table[~table.status.isin(UNUSABLE)]


def nearest(table, P0=None, u_p=None, law=None):
    """The usable row closest to (P0, u_p) for a law, or None."""
    t = usable(table)
    t = t if law is None else t[t.law == law]
    if t.empty:
        return None
    score = np.zeros(len(t))
    if P0 is not None:
        score += np.abs(np.log(t.P0_target / P0))
    if u_p is not None:
        score += np.abs(np.log(t.u_p / u_p))
    return t.iloc[int(np.argmin(score))]


def draw_chains(ax, x, y, radius, id1, id2, F, first=4, title=""):
    """Granules as circles, force chains as lines between centres, width proportional to force."""
    from matplotlib.collections import EllipseCollection
    ax.add_collection(EllipseCollection(2 * radius, 2 * radius, 0, units="xy", offsets=np.c_[x, y],
                                        transOffset=ax.transData, facecolors="0.9", edgecolors="0.6",
                                        linewidths=0.2))
    between = (id1 >= first) & (id2 >= first)
    if between.any() and np.max(F[between]) > 0:
        i, j = id1[between] - first, id2[between] - first
        segments = np.stack([np.c_[x[i], y[i]], np.c_[x[j], y[j]]], axis=1)
        widths = 2.5 * F[between] / np.percentile(F[between], 99)
        ax.add_collection(LineCollection(segments, linewidths=np.clip(widths, 0.05, 4), colors="k"))
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def fig1_packing(table, states_dir, out_dir):
    row = nearest(table, P0=102e3, law="brake") if (table.law == "brake").any() else nearest(table, P0=102e3)
    net = dict(np.load(states_dir / row.state / "network.npz"))
    fig, axes = plt.subplots(2, 1, figsize=(12, 4))
    fig.subplots_adjust(hspace=0.75)
    draw_chains(axes[0], net["fill_x"], net["fill_y"], net["radius"], np.zeros(0, int), np.zeros(0, int),
                np.zeros(0), title="random fill, before jamming")
    draw_chains(axes[1], net["x"], net["y"], net["radius"], net["contact_id1"].astype(int),
                net["contact_id2"].astype(int), net["contact_F"],
                title=f"jammed at P0 = {row.P0 / 1e3:.0f} kPa ({LAW_NAME[row.law]}), force chains")
    return save(fig, out_dir, "fig01_packing")


def fig2_yielded(table, out_dir):
    """Per P0: the fraction of contacts past yield after the switch to Brake (d_max > d_y), and the
    elastic state's prediction (F > F_y), one point per pressure each."""
    fig, ax = plt.subplots(figsize=(5, 3.5))
    brake = usable(table)
    brake = brake[brake.law == "brake"].drop_duplicates("state").sort_values("P0_target")
    if brake.empty:
        missing(ax, "elastoplastic states")
    else:
        ax.plot(brake.P0_target / 1e3, brake.state_yielded_fraction, "s-", label="after the switch (d_max > d_y)")
    elastic = table.drop_duplicates("P0_target").sort_values("P0_target")
    ax.plot(elastic.P0_target / 1e3, elastic.elastic_over_yield_fraction, "o:", label="elastic state: F > F_y")
    ax.set_xlabel("P0 (kPa)")
    ax.set_ylabel("fraction of yielded contacts")
    ax.legend(fontsize=8)
    return save(fig, out_dir, "fig02_yielded_fraction")


def fig3_chains(table, runs_dir, out_dir):
    fig, axes = plt.subplots(3, 1, figsize=(12, 6))
    fig.subplots_adjust(hspace=0.75)
    weak, strong = nearest(table, P0=102e3, u_p=0.8, law="brake"), nearest(table, P0=102e3, u_p=70, law="brake")
    panels = [(weak, 0, "before impact"), (weak, None, "weak shock"), (strong, None, "strong shock")]
    for ax, (row, which, label) in zip(axes, panels):
        if row is None:
            missing(ax, "elastoplastic runs")
            continue
        s = RunData(runs_dir / row.key).series
        frames = np.unique(s["snapshot_frame"])
        frame = frames[0] if which == 0 else frames[len(frames) // 2]
        sel = s["snapshot_frame"] == frame
        draw_chains(ax, s["x"][frame], s["y"][frame], s["radius"], s["snapshot_id1"][sel],
                    s["snapshot_id2"][sel], s["snapshot_F"][sel],
                    title=f"{label}: u_p = {row.u_p:g} m/s, P0 = {row.P0 / 1e3:.0f} kPa, t = {s['t'][frame] * 1e3:.2f} ms")
    return save(fig, out_dir, "fig03_force_chains")


def fig4_profiles(table, runs_dir, out_dir):
    fig, axes = plt.subplots(2, 2, figsize=(10, 6), sharex=True)
    for i, u_p in enumerate((0.8, 70.0)):
        for j, law in enumerate(("hertz", "brake")):
            ax = axes[i, j]
            row = nearest(table, P0=212e3, u_p=u_p, law=law)
            if row is None:
                missing(ax, f"{law} runs")
                continue
            run = RunData(runs_dir / row.key)
            s = run.series
            for k in np.linspace(1, len(s["t"]) - 1, 6).astype(int):
                c, m = profile(s["x"][k], s["vx"][k], run.x_piston0, float(s["x_right"]))
                ax.plot(c, m / row.u_p, label=f"{s['t'][k] * 1e3:.2f} ms")
            ax.set_title(f"{LAW_NAME[law]}, u_p = {row.u_p:g} m/s, P0 = {row.P0 / 1e3:.0f} kPa", fontsize=9)
            ax.set_ylabel("mean v_x / u_p")
            ax.legend(fontsize=6)
    for ax in axes[-1]:
        ax.set_xlabel("x (m)")
    return save(fig, out_dir, "fig04_front_profiles")


def fig5_xt(table, runs_dir, out_dir):
    fig, ax = plt.subplots(figsize=(6, 4))
    row = nearest(table, P0=212e3, u_p=70, law="brake")
    if row is None:
        missing(ax, "elastoplastic runs")
    else:
        run = RunData(runs_dir / row.key)
        for j, thr in enumerate(run.thresholds):
            ax.plot(run.series["t"] * 1e3, run.fronts[:, j], label=f"{thr:g} m/s")
        ax.set_title(f"u_p = {row.u_p:g} m/s, P0 = {row.P0 / 1e3:.0f} kPa (Brake)", fontsize=9)
        ax.legend(title="threshold", fontsize=7)
    ax.set_xlabel("t (ms)")
    ax.set_ylabel("front position x (m)")
    return save(fig, out_dir, "fig05_xt_thresholds")


def mark_unsteady(ax, x, rows, line):
    """Open markers over the runs whose two front-speed estimates differ by more than 1%."""
    flagged = (rows.front_unsteady == True).to_numpy()  # noqa: E712 (NaN for unusable runs)
    if flagged.any():
        ax.plot(np.asarray(x)[flagged], rows.v_s.to_numpy()[flagged], "o", mfc="white",
                mec=line[0].get_color(), zorder=3)


def speed_panels(table, law, out_dir, name, bounds):
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    t = table[(table.law == law) & np.isfinite(table.v_s)]
    if t.empty:
        missing(a, f"{law} runs")
        missing(b, f"{law} runs")
        return save(fig, out_dir, name)
    for u_p, g in t.groupby("u_p"):
        g = g.sort_values("P0")
        line = a.errorbar(g.P0 / 1e3, g.v_s, yerr=g.v_s_err, marker="o", label=f"u_p = {u_p:g} m/s")
        mark_unsteady(a, g.P0 / 1e3, g, line)
        if len(g) >= 2:  # fit v_s = A P0^(1/6)
            A = np.exp(np.mean(np.log(g.v_s) - np.log(g.P0) / 6))
            P = np.geomspace(g.P0.min(), g.P0.max(), 30)
            a.plot(P / 1e3, A * P ** (1 / 6), "k:", lw=0.8)
    if bounds:
        s = t.drop_duplicates("state").sort_values("P0")
        a.plot(s.P0 / 1e3, s.c_sound, "g^-", label="sound speed (Liao-Chan, kn)")
        a.plot(s.P0 / 1e3, s.c_max, "rv-", label="upper bound (Liao-Chan, K_max)")
        a.plot(s.P0 / 1e3, s.v_max_1d, "m--", label="V_max,1D (big-big chain, K_max)")
    a.set_xscale("log")
    a.set_yscale("log")
    a.set_xlabel("P0 (kPa)")
    a.set_ylabel("front speed v_s (m/s)")
    a.legend(fontsize=6, title="dotted: P0^(1/6) fits; open: front not steady", title_fontsize=7)
    for P0, g in t.groupby("P0_target"):
        g = g.sort_values("u_p")
        line = b.errorbar(g.u_p, g.v_s, yerr=g.v_s_err, marker="o", label=f"P0 = {P0 / 1e3:g} kPa")
        mark_unsteady(b, g.u_p, g, line)
    strong = t[t.u_p >= 10]
    if law == "hertz" and len(strong) >= 1:  # the strong-shock scaling of Hertz contacts
        u = np.geomspace(strong.u_p.min(), t.u_p.max(), 20)
        A = np.exp(np.mean(np.log(strong.v_s) - np.log(strong.u_p) / 5))
        b.plot(u, A * u ** 0.2, "k:", label="u_p^(1/5)")
    b.set_xscale("log")
    b.set_yscale("log")
    b.set_xlabel("u_p (m/s)")
    b.set_ylabel("front speed v_s (m/s)")
    b.legend(fontsize=7)
    fig.suptitle(LAW_NAME[law])
    return save(fig, out_dir, name)


def per_up(table, column, ylabel, out_dir, name, law=None, ylog=False):
    fig, ax = plt.subplots(figsize=(5.5, 4))
    t = table if law is None else table[table.law == law]
    if t.empty:
        missing(ax, f"{law} runs")
    for (P0, lw), g in t.groupby(["P0_target", "law"]):
        g = g.sort_values("u_p")
        ax.plot(g.u_p, g[column], label=f"P0 = {P0 / 1e3:g} kPa, {lw}", **LAW_STYLE[lw])
    ax.set_xscale("log")
    if ylog:
        ax.set_yscale("log")
    ax.set_xlabel("u_p (m/s)")
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=7)
    return save(fig, out_dir, name)


def fig10_new_contacts(table, runs_dir, out_dir):
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    P0 = nearest(table, P0=102e3).P0_target
    runs = usable(table)
    for _, row in runs[runs.P0_target == P0].sort_values(["law", "u_p"]).iterrows():
        s = RunData(runs_dir / row.key).series
        a.plot(s["t"] * 1e3, s["n_new"], label=f"{row.law}, u_p = {row.u_p:g} m/s", **{"ls": LAW_STYLE[row.law]["ls"]})
    a.set_xlabel("t (ms)")
    a.set_ylabel("new contacts N_nc")
    a.set_title(f"P0 = {P0 / 1e3:g} kPa", fontsize=9)
    a.legend(fontsize=7)
    for (P0_, lw), g in table.groupby(["P0_target", "law"]):
        g = g.sort_values("u_p")
        b.plot(g.u_p, g.N_nc_per_m, label=f"P0 = {P0_ / 1e3:g} kPa, {lw}", **LAW_STYLE[lw])
    b.set_xscale("log")
    b.set_xlabel("u_p (m/s)")
    b.set_ylabel("N_nc per front distance (1/m)")
    b.legend(fontsize=7)
    return save(fig, out_dir, "fig10_new_contacts")


def all_figures(table: pd.DataFrame, runs_dir: Path, states_dir: Path, out_dir: Path) -> list[Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    paths += fig1_packing(table, states_dir, out_dir)
    paths += fig2_yielded(table, out_dir)
    paths += fig3_chains(table, runs_dir, out_dir)
    paths += fig4_profiles(table, runs_dir, out_dir)
    paths += fig5_xt(table, runs_dir, out_dir)
    paths += speed_panels(table, "hertz", out_dir, "fig06_speed_elastic", bounds=False)
    paths += speed_panels(table, "brake", out_dir, "fig07_speed_elastoplastic", bounds=True)
    paths += per_up(table, "dEp_over_W", "Delta E_p,tot / W", out_dir, "fig08_dissipation", law="brake")
    paths += per_up(table, "dynamic_pressure", "dynamic pressure on the piston (Pa)", out_dir,
                    "fig09_dynamic_pressure", ylog=True)
    paths += fig10_new_contacts(table, runs_dir, out_dir)
    return paths
