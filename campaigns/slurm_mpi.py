"""A SLURM job for one impact in LAMMPS over MPI ranks, the scene past one machine, beside the
campaign arrays of campaigns/slurm.py.

    python3 -m campaigns.slurm_mpi STATE_DIR OUT_DIR --u_p U --t_end T [--ranks 4] [--nodes 1]
        [--dt DT] [--record_interval S] [--mpi pmix] [--time 2:00:00] [--mem-per-cpu 2G]
        [--partition P] [--account A] [--submit]

writes OUT_DIR's job script (beside OUT_DIR, as OUT_DIR.sbatch) and with --submit hands it to
sbatch. The job runs crosscheck.lammps_run on the jammed state with `srun --mpi=MPI` as LAMMPS's
launcher: ranks and nodes are the job's --ntasks and --nodes; the run directory appears complete or
not at all (lammps_run builds it aside).
"""

from __future__ import annotations

import argparse
import shlex
import subprocess
import sys
from pathlib import Path

from protocol.params import ImpactParams
from protocol.store import ROOT, WORK, atomic_write_text

#: LAMMPS allocated 8.8 MB for the 22,000-granule channel on one rank (its log, 2026-12-17); the limits
#: leave room for channels a hundred times larger and for the job's Python, which reads the records
DEFAULTS = {"time": "2:00:00", "mem_per_cpu": "2G", "mpi": "pmix"}


def job_script(state_dir: Path, out_dir: Path, u_p: float, t_end: float, ranks: int = 2, nodes: int = 1,
               dt: float = ImpactParams.dt, record_interval: float = ImpactParams.record_interval,
               mpi: str = DEFAULTS["mpi"], time: str = DEFAULTS["time"], mem_per_cpu: str = DEFAULTS["mem_per_cpu"],
               partition: str | None = None, account: str | None = None) -> str:
    """The job's text; every path absolute."""
    if ranks < 1 or nodes < 1 or nodes > ranks:
        raise ValueError(f"need ranks >= nodes >= 1, got ranks = {ranks}, nodes = {nodes}")
    out_dir, state_dir = out_dir.resolve(), state_dir.resolve()
    header = [f"--job-name=lammps-{out_dir.name[:40]}", f"--nodes={nodes}", f"--ntasks={ranks}", "--cpus-per-task=1",
              f"--time={time}", f"--mem-per-cpu={mem_per_cpu}", f"--output={out_dir.parent / 'logs' / '%x-%j.log'}"]
    header += [f"--{name}={value}" for name, value in (("partition", partition), ("account", account)) if value]
    command = [sys.executable, "-m", "crosscheck.lammps_run", str(state_dir), str(out_dir), "--u_p", repr(u_p),
               "--t_end", repr(t_end), "--dt", repr(dt), "--record_interval", repr(record_interval),
               "--launcher", f"srun --mpi={mpi} --ntasks={ranks} --nodes={nodes}"]
    return "\n".join(["#!/bin/bash", *(f"#SBATCH {line}" for line in header),
                      "# one LAMMPS impact over MPI (campaigns/slurm_mpi.py); the run directory is complete or absent",
                      "set -euo pipefail", f"export SHOCK_WORKDIR={shlex.quote(str(WORK))}",
                      f"cd {shlex.quote(str(ROOT))}", shlex.join(command), ""])


def write(out_dir: Path, text: str) -> Path:
    script = out_dir.resolve().with_name(out_dir.name + ".sbatch")
    (script.parent / "logs").mkdir(parents=True, exist_ok=True)
    atomic_write_text(script, text)
    return script


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python3 -m campaigns.slurm_mpi", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("state_dir", type=Path)
    p.add_argument("out_dir", type=Path)
    p.add_argument("--u_p", type=float, required=True)
    p.add_argument("--t_end", type=float, required=True)
    p.add_argument("--ranks", type=int, default=2)
    p.add_argument("--nodes", type=int, default=1)
    p.add_argument("--dt", type=float, default=ImpactParams.dt)
    p.add_argument("--record_interval", type=float, default=ImpactParams.record_interval)
    p.add_argument("--mpi", default=DEFAULTS["mpi"], help="srun's --mpi plugin (`srun --mpi=list`)")
    p.add_argument("--time", default=DEFAULTS["time"])
    p.add_argument("--mem-per-cpu", dest="mem_per_cpu", default=DEFAULTS["mem_per_cpu"])
    p.add_argument("--partition")
    p.add_argument("--account")
    p.add_argument("--submit", action="store_true", help="sbatch the job once written")
    a = p.parse_args(argv)
    if not (a.state_dir / "manifest.json").exists():
        print(f"slurm_mpi: {a.state_dir}: not a jammed state (no manifest.json)", file=sys.stderr)
        return 1
    try:
        text = job_script(a.state_dir, a.out_dir, a.u_p, a.t_end, a.ranks, a.nodes, a.dt, a.record_interval, a.mpi,
                          a.time, a.mem_per_cpu, a.partition, a.account)
    except ValueError as error:
        print(f"slurm_mpi: {error}", file=sys.stderr)
        return 1
    script = write(a.out_dir, text)
    print(f"slurm_mpi: wrote {script}")
    if a.submit:
        proc = subprocess.run(["sbatch", "--parsable", str(script)], capture_output=True, text=True)
        if proc.returncode != 0:
            print(f"slurm_mpi: sbatch failed: {proc.stderr.strip()}", file=sys.stderr)
            return 1
        print(f"slurm_mpi: submitted job {proc.stdout.strip()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
