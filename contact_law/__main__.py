"""Command line of the numpy law.

    python3 -m contact_law yield-forces [--material NAME]   R*, d_y, F_y of the five pair types, as JSON
    python3 -m contact_law cxx-defaults          the brass 260 defaults as a C++ header
    python3 -m contact_law check-material PATH   refuse an invalid material file (one line naming the field)
"""

import argparse
import json
import sys

from .brake import DEFAULT_MATERIAL, FIELDS, Material, material_names, pair_types


def yield_forces(args):
    pairs = pair_types(Material.named(args.material), args.d_small, args.d_big)
    table = {name: {"R_star": p.R_star, "d_y": p.d_y, "F_y": p.F_y} for name, p in pairs.items()}
    json.dump(table, sys.stdout, indent=2)
    print()


def cxx_defaults(_args):
    """The BrakeMat's compiled defaults: the default material (its loader refuses what the law would)."""
    values = Material.named(DEFAULT_MATERIAL).as_dict()
    print(f"// Generated from contact_law/materials/{DEFAULT_MATERIAL}.json by `python3 -m contact_law cxx-defaults`.")
    print("#pragma once")
    for key in FIELDS:
        print(f"#define BRAKE_DEFAULT_{key.upper()} {values[key]!r}")


def check_material_file(args):
    try:
        material = Material.from_file(args.path)
    except ValueError as error:
        print(f"material: {error}", file=sys.stderr)
        return 1
    json.dump(material.as_dict(), sys.stdout)
    print()
    return 0


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python3 -m contact_law", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("yield-forces", help="R*, d_y and F_y of the five pair types (JSON)")
    p.add_argument("--d-small", type=float, default=0.02, help="small diameter, m")
    p.add_argument("--d-big", type=float, default=0.04, help="big diameter, m")
    p.add_argument("--material", default=DEFAULT_MATERIAL, choices=material_names(),
                   help=f"a file of contact_law/materials (default {DEFAULT_MATERIAL})")
    p.set_defaults(func=yield_forces)
    sub.add_parser("cxx-defaults", help="brass 260 defaults as a C++ header").set_defaults(
        func=cxx_defaults)
    p = sub.add_parser("check-material", help="read a material file as the runs do; refuse it if invalid")
    p.add_argument("path")
    p.set_defaults(func=check_material_file)
    args = parser.parse_args(argv)
    return args.func(args) or 0


if __name__ == "__main__":
    sys.exit(main())
