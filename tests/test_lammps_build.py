"""LAMMPS is built with only the styles the project uses (setup/lammps_styles.py): the choice keeps
the styles named and whatever a kept file includes, and every style the project's inputs name is kept."""

import importlib.util
from itertools import product

import numpy as np

from conftest import ROOT, write

spec = importlib.util.spec_from_file_location("lammps_styles", ROOT / "setup" / "lammps_styles.py")
lammps_styles = importlib.util.module_from_spec(spec)
spec.loader.exec_module(lammps_styles)

#: LAMMPS's own commands (input.cpp), which are no styles and cannot be deleted
BUILT_IN = {"atom_modify", "atom_style", "boundary", "comm_modify", "compute", "dimension", "dump", "dump_modify",
            "fix", "group", "neigh_modify", "neighbor", "pair_coeff", "pair_style", "region", "thermo",
            "thermo_modify", "thermo_style", "timestep", "unfix", "units", "variable"}
STYLED = {"fix": "Fix", "compute": "Compute", "dump": "Dump"}  # `KIND ID GROUP STYLE ...`


def test_the_choice_keeps_named_styles_other_kinds_and_what_kept_files_include(tmp_path):
    write(tmp_path, "lammps.cpp", '#include "fix_nve.h"\n')
    write(tmp_path, "fix_nve.h", "FixStyle(nve,FixNVE);\n")
    write(tmp_path, "fix_nve.cpp", '#include "fix_spring.h"\n')  # kept: a kept file includes it
    write(tmp_path, "fix_spring.h", "FixStyle(spring,FixSpring);\n")
    write(tmp_path, "fix_langevin.h", "FixStyle(langevin,FixLangevin);\n")
    write(tmp_path, "fix_langevin.cpp", '#include "pair_soft.h"\n')  # deleted: its include does not count
    write(tmp_path, "pair_soft.h", "PairStyle(soft,PairSoft);\n")
    write(tmp_path, "region_cone.h", "RegionStyle(cone,RegCone);\n")  # a kind kept whole
    write(tmp_path, "GRANULAR/pair_gran_hooke.h", "PairStyle(gran/hooke,PairGranHooke);\n")
    write(tmp_path, "GRANULAR/pair_granular.h", "PairStyle(granular,PairGranular);\n")
    assert lammps_styles.unused(tmp_path) == {"fix_langevin", "pair_soft", "GRANULAR/pair_gran_hooke"}


def chain():
    """Ten granules in a row between the channel's walls: enough for input_script to write an impact."""
    r = 0.01
    return {"x": r + 2 * r * np.arange(10), "y": np.full(10, r), "radius": np.full(10, r), "mass": np.ones(10),
            "faces": np.array([0.0, 0.2, 0.0, 0.04])}


def test_every_style_the_projects_inputs_name_is_kept():
    """The cross-check's and the benchmark's LAMMPS inputs, over every option input_script has."""
    from contact_law import Material
    from crosscheck.lammps_run import input_script
    lines = set()
    options = product(("region", "plane"), (1, 10), (True, False), (True, False), (True, False), (True, False),
                      (True, False), ("hertz", "brake"))
    for walls, every, spin, planar, forces, energies, frames, law in options:
        script = input_script(chain(), Material.brass260(), 10.0, 1e-7, 100, 10, skin=2e-3, fixed_walls=walls,
                              neigh_every=every, rotations=spin, enforce_2d=planar, piston_force=forces,
                              energy_file=energies, frames=frames, precise=True, law=law, history=law == "brake")
        lines |= {tuple(line.split("#")[0].split()) for line in script.splitlines() if line.split("#")[0].strip()}
    named = set()
    for words in lines:
        kind = words[0]
        if kind in STYLED:
            named.add((STYLED[kind], words[3]))
        elif kind == "pair_style":
            named.add(("Pair", words[1]))
        elif kind not in BUILT_IN:
            named.add(("Command", kind))
    assert ("Fix", "wall/gran/region") in named and ("Command", "run") in named  # the inputs were read
    missing = {(kind, name) for kind, name in named if name not in lammps_styles.KEPT[kind]}
    assert not missing, f"styles the inputs name that setup/lammps_styles.py deletes: {sorted(missing)}"


def test_every_kept_style_is_registered_in_the_built_tree():
    """Each name of KEPT is a style a header of the cached, chosen tree registers: a misspelt or
    renamed style would keep nothing and leave its input to fail."""
    src = (ROOT / "build" / "lammps" / "lmp").resolve().parents[2] / "src" / "src"
    registered = {found for folder in lammps_styles.FOLDERS for header in (src / folder).glob("*.h")
                  for found in lammps_styles.STYLE.findall(header.read_text(errors="replace"))}
    assert len(registered) > 100  # the tree was read
    missing = {(kind, name) for kind, names in lammps_styles.KEPT.items() for name in names} - registered
    assert not missing, f"kept by setup/lammps_styles.py but registered by no header: {sorted(missing)}"
