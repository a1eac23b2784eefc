"""Which of LAMMPS's style sources the project builds: those its inputs name, and what they need.

LAMMPS compiles every pair, fix, compute, dump and command style of its core and of each package it
is given, most of them for simulations this project never runs. This keeps, of the style kinds in
TRIMMED, only the styles in KEPT (those the project's inputs name, crosscheck/ and benchmarks/, and
those LAMMPS creates by name itself), and any source a kept file includes; every other kind (atom
styles, regions, neighbour lists, integrators) is kept whole. The rest is named for
setup/build_lammps.sh to delete from the unpacked tree before configuring.

    usage: lammps_styles.py SRC_DIR     SRC_DIR is LAMMPS's src/; prints the files to delete, one per
                                        line, relative to SRC_DIR (and how many are kept, on standard error)

An input that names a style not kept fails in LAMMPS with "Unrecognized ... style": add it to KEPT.
"""

import re
import sys
from pathlib import Path

# the folders chosen from: the core and the one package built (-DPKG_GRANULAR=yes)
FOLDERS = (".", "GRANULAR")
TRIMMED = ("Pair", "Fix", "Compute", "Bond", "Angle", "Dihedral", "Improper", "KSpace", "Dump", "Command", "Minimize")
KEPT = {
    "Pair": {"granular", "hybrid", "hybrid/overlay", "zero"},
    # the project's own (Brake's contact sums), the walls, integrators, records and stops; then the
    # fixes LAMMPS adds by name (neighbour history, stores, minimiser, restart, groups)
    "Fix": {"brake/contacts", "wall/gran", "wall/gran/region", "nve", "nve/sphere", "enforce2d", "move",
            "ave/time", "halt", "setforce", "aveforce", "property/atom",
            "NEIGH_HISTORY", "STORE/ATOM", "STORE/GLOBAL", "STORE/LOCAL", "MINIMIZE", "DUMMY", "READ_RESTART", "GROUP"},
    # those of the inputs, and thermo's own (temp, pressure, pe)
    "Compute": {"ke", "reduce", "reduce/region", "pair", "property/atom", "erotate/sphere", "temp/sphere",
                "temp", "pressure", "pe"},
    "Dump": {"custom", "atom"},
    "Command": {"create_atoms", "create_box", "delete_atoms", "displace_atoms", "read_data", "run", "set",
                "velocity", "info", "read_restart", "write_data", "write_restart"},
    "Minimize": {"cg"},  # the default LAMMPS makes at start
}
STYLE = re.compile(r"^(\w+?)Style\(\s*([^,\s)]+)\s*,", re.M)
INCLUDE = re.compile(r'#include\s+"([^"]+)\.h"')


def sources(src: Path) -> dict[str, list[Path]]:
    """The headers and sources of the chosen folders, by path without suffix (GRANULAR/pair_granular)."""
    out: dict[str, list[Path]] = {}
    for folder in FOLDERS:
        for path in sorted((src / folder).glob("*")):
            if path.suffix in (".h", ".cpp"):
                out.setdefault(str(path.relative_to(src).with_suffix("")), []).append(path)
    return out


def unused(src: Path) -> set[str]:
    """The styles whose every registered name is of a trimmed kind and not kept, less any a kept file
    includes (directly or through others)."""
    texts = {stem: [(p.suffix, p.read_text(errors="replace")) for p in paths] for stem, paths in sources(src).items()}
    drop = set()
    for stem, files in texts.items():
        names = [n for suffix, text in files if suffix == ".h" for n in STYLE.findall(text)]
        if names and all(kind in TRIMMED and name not in KEPT.get(kind, ()) for kind, name in names):
            drop.add(stem)
    # what each file includes, as stems of the tree (an include resolves beside its file, then in src/)
    includes = {}
    for stem, files in texts.items():
        folder = f"{Path(stem).parent}/".removeprefix("./")
        includes[stem] = {c for _, text in files for i in INCLUDE.findall(text) for c in (i, folder + i)}
    changed = True
    while changed:
        kept_includes = set().union(*(includes[stem] for stem in texts if stem not in drop))
        changed = bool(drop & kept_includes)
        drop -= kept_includes
    return drop


def main(argv) -> int:
    if len(argv) != 2 or not (Path(argv[1]) / "lammps.cpp").is_file():
        print(__doc__, file=sys.stderr)
        return 2
    src = Path(argv[1])
    drop = unused(src)
    every = [p for paths in sources(src).values() for p in paths]
    files = sorted(str(p.relative_to(src)) for p in every if str(p.relative_to(src).with_suffix("")) in drop)
    kept = sum(p.suffix == ".cpp" for p in every) - sum(f.endswith(".cpp") for f in files)
    print(f"lammps_styles: keeping {kept} sources, deleting {len(files)} files of unused styles", file=sys.stderr)
    print("\n".join(files))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
