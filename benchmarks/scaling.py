"""How the step's cost grows with the channel, from the study's 0.4 m x 4 m (1,375 granules) to 16
times as many granules, in two shapes: wider (0.4 to 6.4 m across, 4 m long) and longer (0.4 m
across, 4 to 64 m long). Brake, P0 = 102 kPa, u_p = 10 m/s, dt = 1e-7 s, one thread
(benchmarks/yade_steps.py): the impacts' step on arrays (yade_scripts/ArrayStep.hpp, with its
stability watch every 10 steps, as the runs), YADE's engines as the scenes run them (the memory
prefetch of the interaction loop and the integrator, malloc's heap in huge pages), and YADE's
engines without either; the fastest of interleaved rounds; the peak memory (RSS) of each process. The exponent b of cost per step ~ N^b is the
least-squares slope of log cost against log N, per shape (b = 1: a flat cost per granule-step).

The states: the study's jammed Brake state, and for the larger channels copies of it tiled along
or across the channel (benchmarks/tiled_state.py: mirrored copies, relaxed briefly), which are
made in seconds where jamming 5,500 granules takes minutes. The jamming column is what
`yade_scripts/run.py --jam_only` costs for a fresh state of that channel, up to --jam-up-to
granules (jamming grows faster than N), with its exponent (jam time ~ N^b) per shape, split into
the minimiser's energy evaluations and their cost, each with its own exponent. Writes
results/benchmark/scaling.{csv,md,png}; --from-csv redraws the table and figure of a run's csv.

    python3 -m benchmarks.scaling [--repeats 3] [--jam-up-to 5500] [--from-csv results/benchmark/scaling.csv]
"""

import argparse
import json
import os
import subprocess
import tempfile
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from protocol.params import Channel, JamParams  # noqa: E402
from protocol.store import ROOT, WORK, atomic_path, atomic_write_text  # noqa: E402

YADE = ROOT / "bin" / "yade"
P0 = 102e3
BASE = Channel()  # 0.4 m x 4 m, 1375 granules
#: copies of the base channel (along x, across y) and the shape they make
TILINGS = ((1, 1, "both"), (1, 2, "wider"), (1, 4, "wider"), (1, 8, "wider"), (1, 16, "wider"),
           (2, 1, "longer"), (4, 1, "longer"), (8, 1, "longer"), (16, 1, "longer"))
#: granule-steps timed per configuration (steps = this / N, at least MIN_STEPS), of YADE's engines;
#: the array step, some 5x faster, takes ARRAY_FACTOR times as many
GRANULE_STEPS = 2e6
ARRAY_FACTOR = 5
MIN_STEPS = 200


def channel_of(nx, ny) -> Channel:
    return Channel(width=BASE.width * ny, length=BASE.length * nx, n_granules=BASE.n_granules * nx * ny)


def run_yade(args, threads=1, env=None):
    """bin/yade -n -jT args (env: variables added to the environment); returns (wall seconds, peak
    RSS in MB) of the process."""
    t0 = time.perf_counter()
    proc = subprocess.Popen([str(YADE), "-n", f"-j{threads}", "-x", *map(str, args)], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env={**os.environ, **(env or {})})
    _, status, usage = os.wait4(proc.pid, 0)  # the child's own rusage (bin/yade execs python)
    wall = time.perf_counter() - t0
    if os.waitstatus_to_exitcode(status) != 0:
        raise RuntimeError(f"{' '.join(map(str, args))} failed: {proc.stderr.read().decode()[-2000:]}")
    proc.stderr.close()
    return wall, usage.ru_maxrss / 1024


def channel_options(channel: Channel):
    return ["--width", channel.width, "--length", channel.length, "--n_granules", channel.n_granules]


def jam(channel: Channel, states: Path) -> dict:
    """A fresh Brake state of the channel (the elastic one first): the process's wall time, its
    peak memory and the minimisation's share, as the jam reports it."""
    wall, rss = run_yade(["yade_scripts/run.py", "--jam_only", "--P0", P0, "--law", "brake", "--states", states,
                          *channel_options(channel)])
    elastic = JamParams(P0=P0, law="hertz", channel=channel)
    report = json.loads((states / elastic.key / "manifest.json").read_text())["report"]
    return {"jam_s": wall, "jam_rss_mb": rss, "minimisation_s": report.get("minimisation_time_s"),
            "evaluations": report["minimisation"].get("evaluations"),
            "state": states / JamParams(P0=P0, law="brake", channel=channel).key}


#: what a fresh jam reports (the minimiser's energy evaluations: the iterations and their line searches)
JAM_COLUMNS = ("jam_s", "jam_rss_mb", "minimisation_s", "evaluations")


def tile(source: Path, nx, ny, out: Path) -> Path:
    run_yade(["benchmarks/tiled_state.py", source, out, nx, ny])
    return out


#: the steps timed, (options of benchmarks/yade_steps.py, environment, steps factor): the array step
#: of the impacts; YADE's engines as the scenes run them (the prefetch of the interaction loop and
#: the integrator at their defaults, malloc's heap in huge pages as bin/yade sets it); and YADE's
#: engines without either
STEPS = {"": (["--array-step", "--probe", 10], {}, ARRAY_FACTOR), "_yade": ([], {}, 1),
         "_no_prefetch": (["--prefetch", 0], {"YADE_HUGE_PAGES": "0"}, 1)}
LABELS = {"": "array step", "_yade": "YADE's engines", "_no_prefetch": "YADE's, no prefetch, no huge pages"}


def steps_rate(state: Path, steps: int, step) -> dict:
    """benchmarks/yade_steps.py on the state, one thread: its rates and the process's peak memory."""
    options, env, factor = step
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out.json"
        _, rss = run_yade(["benchmarks/yade_steps.py", state, "brake", steps * factor, out, *options], env=env)
        return {**json.loads(out.read_text()), "rss_mb": rss}


def measure(repeats, jam_up_to):
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        states = Path(tmp)
        print(f"scaling: jamming the study's channel, {BASE.n_granules} granules", flush=True)
        base = jam(BASE, states)
        configs = []
        for nx, ny, shape in TILINGS:
            ch = channel_of(nx, ny)
            row = {"shape": shape, "width": ch.width, "length": ch.length, "granules": ch.n_granules,
                   "state": "jammed" if (nx, ny) == (1, 1) else f"{nx} x {ny} tiled copies"}
            if (nx, ny) == (1, 1):
                row.update({k: base[k] for k in JAM_COLUMNS})
                state = base["state"]
            else:
                if ch.n_granules <= jam_up_to:
                    print(f"scaling: jamming {ch.width:g} m x {ch.length:g} m, {ch.n_granules} granules", flush=True)
                    row.update({k: v for k, v in jam(ch, states).items() if k != "state"})
                print(f"scaling: tiling {nx} x {ny} copies", flush=True)
                state = tile(base["state"], nx, ny, states / f"tiled-{nx}x{ny}")
            configs.append((row, state, max(MIN_STEPS, round(GRANULE_STEPS / ch.n_granules))))
        timings = {(i, name): [] for i in range(len(configs)) for name in STEPS}
        for round_ in range(repeats):
            print(f"scaling: round {round_ + 1} of {repeats}", flush=True)
            for (i, name), mine in timings.items():
                mine.append(steps_rate(configs[i][1], configs[i][2], STEPS[name]))
        for i, (row, _, steps) in enumerate(configs):
            n = row["granules"]
            for name in STEPS:
                mine = timings[i, name]
                best = max(m["steps_per_cpu_s"] for m in mine)
                row[f"cpu_us_per_granule_step{name}"] = 1e6 / (best * n)
                row[f"us_per_granule_step{name}"] = 1e6 / (max(m["steps_per_s"] for m in mine) * n)
                row[f"spread{name}"] = 1 - min(m["steps_per_cpu_s"] for m in mine) / best
                row[f"rss_mb{name}"] = max(m["rss_mb"] for m in mine)
            yade = timings[i, "_yade"]
            row.update(steps=steps, contacts=yade[0]["contacts"], visited=yade[0]["visited"],
                       rebuilds=timings[i, ""][0]["collider_runs"],
                       engine_share={k: v / sum(yade[0]["engine_s"].values()) for k, v in yade[0]["engine_s"].items()})
            rows.append(row)
    return pd.DataFrame(rows)


def of_shape(table, shape):
    """The base channel's row and that shape's."""
    return table[(table["shape"] == shape) | (table["shape"] == "both")].sort_values("granules")


def slope(granules, cost) -> float:
    """The least-squares slope of log cost against log N."""
    return float(np.polyfit(np.log(granules), np.log(cost), 1)[0])


def exponent(table, shape, column):
    """b of the cost per step ~ N^b (column: a cost per granule-step) over the base channel and that shape's."""
    mine = of_shape(table, shape)
    return slope(mine.granules, mine[column] * mine.granules)


def jam_exponent(table, shape, column="jam_s"):
    """b of jam time (or another column) ~ N^b over the jammed channels of that shape (None with
    fewer than two)."""
    mine = with_evaluation_cost(of_shape(table, shape)).dropna(subset=[column])
    return slope(mine.granules, mine[column]) if len(mine) >= 2 else None


def with_evaluation_cost(table):
    """The table with the minimisation's time per energy evaluation (s) where its evaluations are
    known (csvs before 2026-12-24 lack them): jam time = evaluations x this, so the two exponents
    tell whether a jam grows by its iterations or by their cost."""
    if "evaluations" not in table:
        return table.assign(evaluations=np.nan, s_per_evaluation=np.nan)
    return table.assign(s_per_evaluation=table["minimisation_s"] / table["evaluations"])


def figure(table, path):
    fig, (ax, jam, parts) = plt.subplots(1, 3, figsize=(16, 4.4))
    costed = with_evaluation_cost(table)
    for shape, marker, color in (("wider", "o", "C0"), ("longer", "s", "C2")):  # one colour per shape
        mine = of_shape(table, shape)
        for name, style in (("", "-"), ("_yade", "--"), ("_no_prefetch", ":")):
            b = exponent(table, shape, f"cpu_us_per_granule_step{name}")
            ax.plot(mine.granules, mine[f"cpu_us_per_granule_step{name}"], marker + style, color=color,
                    mfc="none" if name else None, label=f"{shape}, {LABELS[name]} (b = {b:.2f})")
        jammed = mine.dropna(subset=["jam_s"])
        for column, style, what in (("jam_s", "-", "whole jam"), ("minimisation_s", ":", "minimisation")):
            b = jam_exponent(table, shape, column)
            if b is not None:
                jam.plot(jammed.granules, jammed[column], marker + style, color=color,
                         mfc="none" if column != "jam_s" else None, label=f"{shape}, {what} (b = {b:.2f})")
        evaluated = of_shape(costed, shape).dropna(subset=["evaluations"])
        for column, style, what in (("evaluations", "-", "energy evaluations"), ("s_per_evaluation", ":", "time per evaluation")):
            b = jam_exponent(table, shape, column)
            if b is not None:
                first = evaluated[column].iloc[0]
                parts.plot(evaluated.granules, evaluated[column] / first, marker + style, color=color,
                           mfc="none" if style == ":" else None, label=f"{shape}, {what} (b = {b:.2f})")
    base = table[table["shape"] == "both"].dropna(subset=["jam_s"])
    n = np.array([BASE.n_granules, table.granules.max()])
    if len(base):  # the goal's slope through the study's channel
        jam.plot(n, float(base.jam_s.iloc[0]) * (n / n[0]) ** 1.5, "k--", lw=0.8, label="N^1.5 from the study's channel")
    parts.plot(n, (n / n[0]) ** 0.5, "k--", lw=0.8, label="N^0.5: evaluations that give a jam ~ N^1.5")
    parts.plot(n, n / n[0], "k:", lw=0.8, label="N")
    for a_, title, label in ((ax, "Brake step, one thread; cost per step ~ N^b", "CPU time per granule-step (µs)"),
                             (jam, "Jamming a fresh state (run.py --jam_only); time ~ N^b", "wall time (s)"),
                             (parts, "The minimisation = evaluations x their cost", "relative to the study's channel")):
        a_.set_xscale("log")
        a_.set_yscale("log")
        ticks = sorted(set(table.granules))
        a_.set_xticks(ticks, [str(int(n)) for n in ticks])
        a_.minorticks_off()
        a_.set_xlabel("granules N")
        a_.set_ylabel(label)
        a_.set_title(title, fontsize=10)
        a_.legend(fontsize=7)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)


def markdown(table, a):
    lines = [f"Step cost against channel size: Brake, P0 = {P0 / 1e3:g} kPa, u_p = 10 m/s, dt = 1e-7 s, one thread, "
             f"{GRANULE_STEPS:.0e} granule-steps per configuration for YADE's engines and {ARRAY_FACTOR} times as many "
             f"for the array step (at least {MIN_STEPS} steps), the fastest of {a.repeats} interleaved rounds (spread: "
             "(fastest - slowest) / fastest, by CPU time). The array step: the impacts' (yade_scripts/ArrayStep.hpp, its "
             "stability watch every 10 steps); YADE's engines as the scenes ran them (the memory prefetch of the "
             "interaction loop and the integrator, malloc's heap in huge pages: bin/yade); and without either "
             "(--prefetch 0, YADE_HUGE_PAGES=0). States: the study's jammed state and tiled copies of it "
             "(benchmarks/tiled_state.py). Jamming: a fresh state by yade_scripts/run.py --jam_only, the whole process "
             "(minimisation alone in brackets). RSS: the process's peak resident memory.", "",
             "| channel | granules | state | contacts | µs of CPU per granule-step, array step | YADE's engines | "
             "no prefetch | array step / YADE's | µs of wall time, array step | Verlet lists | peak RSS (MB), array step "
             "| YADE's | jamming (s) | its peak RSS (MB) | energy evaluations (ns per evaluation and granule) |",
             "|" + "---|" * 15]
    for _, r in with_evaluation_cost(table).iterrows():
        jam = "" if pd.isna(r.get("jam_s")) else f"{r.jam_s:.1f}" + (
            "" if pd.isna(r.get("minimisation_s")) else f" ({r.minimisation_s:.1f})")
        evals = "" if pd.isna(r.evaluations) else f"{int(r.evaluations):,} ({1e9 * r.s_per_evaluation / r.granules:.0f})"
        jam_rss = "" if pd.isna(r.get("jam_rss_mb")) else f"{r.jam_rss_mb:.0f}"
        lines.append(f"| {r.width:g} m x {r.length:g} m | {int(r.granules)} | {r.state} | {int(r.contacts)} | "
                     f"{r.cpu_us_per_granule_step:.4f} ({r.spread:.0%}) | {r.cpu_us_per_granule_step_yade:.3f} "
                     f"({r.spread_yade:.0%}) | {r.cpu_us_per_granule_step_no_prefetch:.3f} ({r.spread_no_prefetch:.0%}) | "
                     f"{r.cpu_us_per_granule_step / r.cpu_us_per_granule_step_yade:.3f} | {r.us_per_granule_step:.4f} | "
                     f"{int(r.rebuilds)} | {r.rss_mb:.0f} | {r.rss_mb_yade:.0f} | {jam} | {jam_rss} | {evals} |")
    lines += ["", "Cost per step ~ N^b (least squares of log cost against log N, the base channel and each shape's), and "
              "the largest over the smallest cost per granule-step:", "",
              "| shape | " + " | ".join(f"b, {LABELS[n]} | largest / smallest" for n in STEPS) + " |",
              "|---|" + "---|---|" * len(STEPS)]
    for shape in ("wider", "longer"):
        mine = table[(table["shape"] == shape) | (table["shape"] == "both")]
        cells = []
        for name in STEPS:
            column = mine[f"cpu_us_per_granule_step{name}"]
            cells.append(f"{exponent(table, shape, f'cpu_us_per_granule_step{name}'):.3f} | {column.max() / column.min():.2f}")
        lines.append(f"| {shape} | " + " | ".join(cells) + " |")
    lines += ["", "Jamming time ~ N^b (least squares over the channels jammed, the base channel and each shape's); "
              "the minimisation's time is its energy evaluations times their cost, each with its own b:", "",
              "| shape | channels jammed | b, whole jam | b, minimisation | b, evaluations | b, time per evaluation |",
              "|---|---|---|---|---|---|"]
    for shape in ("wider", "longer"):
        bs = [jam_exponent(table, shape, c) for c in ("jam_s", "minimisation_s", "evaluations", "s_per_evaluation")]
        sizes = ", ".join(str(int(n)) for n in of_shape(table, shape).dropna(subset=["jam_s"]).granules)
        lines.append(f"| {shape} | {sizes} | " + " | ".join("" if b is None else f"{b:.2f}" for b in bs) + " |")
    for _, r in table.iloc[[0, -1]].iterrows() if "engine_share" in table else ():  # csvs before 2026-12-18 lack it
        lines += ["", f"Where YADE's step goes at {int(r.granules)} granules (its engine timers): "
                  + ", ".join(f"{k} {v:.0%}" for k, v in engine_share(r).items()) + "."]
    return "\n".join(lines) + "\n"


def engine_share(row) -> dict:
    """The share of each engine in YADE's step (a dict; the csv keeps it as JSON)."""
    share = row.engine_share
    return json.loads(share) if isinstance(share, str) else share


def main(argv=None):
    p = argparse.ArgumentParser(prog="python3 -m benchmarks.scaling", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--repeats", type=int, default=3,
                   help="rounds over all sizes and steps, interleaved; each keeps its fastest")
    p.add_argument("--jam-up-to", type=int, default=5500,
                   help="jam fresh states of the channels up to this many granules for the jamming column")
    p.add_argument("--from-csv", type=Path, default=None,
                   help="measure nothing: redraw the table and figure of this scaling.csv (its --repeats given again)")
    a = p.parse_args(argv)
    table = pd.read_csv(a.from_csv) if a.from_csv else measure(a.repeats, a.jam_up_to)
    out = WORK / "results" / "benchmark"
    out.mkdir(parents=True, exist_ok=True)
    csv = table.assign(engine_share=[json.dumps(engine_share(r)) for _, r in table.iterrows()]) if "engine_share" in table else table
    atomic_write_text(out / "scaling.csv", csv.to_csv(index=False))
    figure(table, out / "scaling.png")
    text = markdown(table, a)
    atomic_write_text(out / "scaling.md", text)
    print(text)


if __name__ == "__main__":
    main()
