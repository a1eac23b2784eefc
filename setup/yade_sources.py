"""Which of YADE's plugin sources the project builds: those its scenes' classes need.

YADE compiles every engine, law, geometry and material it ships, most of them for scenes this project
never makes, and that is most of its build. This keeps, in the folders of those plugins, only the
sources reached from the classes the project uses by following #include (a header's sources beside
it come with it), starting also from everything YADE itself always builds (core, lib, the Python
modules, which include some plugins); the rest is named for setup/build_yade.sh to delete from the
unpacked tree before configuring.

    usage: yade_sources.py SRC_DIR      prints the sources to delete, one per line, relative to SRC_DIR
                                        (and how many are kept, on standard error)

A class the project starts using must have its header added to USED (tests/test_yade_build.py checks the
project's C++ includes against the kept sources).
"""

import re
import sys
from pathlib import Path

# the folders whose sources are chosen; everything else YADE builds is kept whole
PRUNED = ("pkg/common", "pkg/dem", "preprocessing/dem")
# what YADE always compiles (the other plugin folders are optional packages, compiled empty here)
ALWAYS_BUILT = ("core", "lib", "py")

# headers of the YADE classes the project's scenes, laws and plugins use (yade_scripts/, contact_law/)
USED = (
    "pkg/common/Bo1_Aabb.hpp",              # Bo1_Sphere_Aabb, Bo1_Box_Aabb
    "pkg/common/Box.hpp",
    "pkg/common/ElastMat.hpp",              # FrictMat
    "pkg/common/ForceResetter.hpp",
    "pkg/common/InsertionSortCollider.hpp",
    "pkg/common/NormShearPhys.hpp",
    "pkg/common/PyRunner.hpp",
    "pkg/common/Sphere.hpp",
    "pkg/dem/GlobalStiffnessTimeStepper.hpp",
    "pkg/dem/HertzMindlin.hpp",             # Ip2_FrictMat_FrictMat_MindlinPhys, Law2_ScGeom_MindlinPhys_Mindlin
    "pkg/dem/Ig2_Box_Sphere_ScGeom.hpp",
    "pkg/dem/Ig2_Sphere_Sphere_ScGeom.hpp",
    "pkg/dem/NewtonIntegrator.hpp",
    "pkg/dem/ScGeom.hpp",
)
# what YADE itself needs: the classes declared only in headers (Sphere, Box, FrictMat, PyRunner,
# ForceResetter, ...) are registered in common.cpp, and `import yade` makes a default engine list of
# the collider, the sphere and facet geometries, FrictPhys and its linear law
ALWAYS = ("pkg/common/common.cpp", "pkg/dem/Ig2_Facet_Sphere_ScGeom.hpp", "pkg/dem/ElasticContactLaw.hpp",
          "pkg/dem/FrictPhys.hpp")

INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]([^>"]+)[>"]', re.M)


def included(path, src):
    """The files of YADE's tree that `path` includes (system headers are not followed)."""
    found = []
    for name in INCLUDE.findall(path.read_text(errors="replace")):
        for base in (src, path.parent, src / "lib"):
            candidate = base / name
            if candidate.is_file():
                found.append(candidate.resolve())
                break
    return found


def closure(roots, src):
    """Every file reached from `roots` by #include, with the sources of each header reached (X.cpp
    beside X.hpp, or X_01.cpp, X_02.cpp, ... where YADE splits one class's source)."""
    seen, todo = set(), [p.resolve() for p in roots]
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        todo += included(path, src)
        if path.suffix == ".hpp":
            todo += path.parent.glob(path.stem + ".cpp")
            todo += path.parent.glob(path.stem + "_*.cpp")
    return seen


def under(path, src, folders):
    """Whether `path` lies in one of `folders` (relative to src)."""
    return str(path.relative_to(src)).startswith(tuple(f + "/" for f in folders))


def to_delete(src, used=USED + ALWAYS):
    """The sources of the PRUNED folders that nothing used reaches, sorted."""
    src = Path(src).resolve()
    for name in used:
        if not (src / name).is_file():
            sys.exit(f"yade_sources.py: {name} is not in {src} (a class of USED was moved or renamed)")
    sources = [p.resolve() for p in src.rglob("*.cpp")]
    always_built = [p for p in sources if under(p, src, ALWAYS_BUILT) and "3rd-party" not in p.parts]
    kept = closure(always_built + [src / n for n in used], src)
    return sorted(str(p.relative_to(src)) for p in sources if under(p, src, PRUNED) and p not in kept)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__.split("\n\n")[2].strip())
    deleted = to_delete(sys.argv[1])
    total = sum(1 for p in Path(sys.argv[1]).rglob("*.cpp") if under(p.resolve(), Path(sys.argv[1]).resolve(), PRUNED))
    print(f"setup: building {total - len(deleted)} of YADE's {total} plugin sources (the others are not used here)",
          file=sys.stderr)
    print("\n".join(deleted))
