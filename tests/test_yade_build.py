"""YADE is built with only the plugins the project uses (setup/yade_sources.py): the choice follows
#include and keeps what is reached, and the built YADE has every class the project names."""

import importlib.util
import re
import subprocess
from pathlib import Path

import pytest

from conftest import DRIVERS, ROOT, run_yade, write

spec = importlib.util.spec_from_file_location("yade_sources", ROOT / "setup" / "yade_sources.py")
yade_sources = importlib.util.module_from_spec(spec)
spec.loader.exec_module(yade_sources)

PROJECT_CPP = sorted(p for d in ("contact_law", "yade_scripts") for p in (ROOT / d).glob("*.[ch]pp"))


def test_the_closure_keeps_what_is_included_and_deletes_the_rest(tmp_path):
    write(tmp_path, "core/Omega.cpp", '#include <pkg/common/Sphere.hpp>\n')
    write(tmp_path, "pkg/common/Sphere.hpp")
    write(tmp_path, "pkg/common/Sphere.cpp")
    write(tmp_path, "pkg/common/Unused.cpp", '#include <pkg/dem/Law.hpp>\n')  # deleted: its include does not count
    write(tmp_path, "pkg/dem/Law.hpp", '#include "Geom.hpp"\n')
    write(tmp_path, "pkg/dem/Law.cpp")
    write(tmp_path, "pkg/dem/Geom.hpp")
    write(tmp_path, "pkg/dem/Geom_01.cpp")                             # split sources of one header
    write(tmp_path, "pkg/dem/Geom_02.cpp")
    write(tmp_path, "pkg/dem/Other.hpp")
    write(tmp_path, "pkg/dem/Other.cpp")
    write(tmp_path, "preprocessing/dem/Shop_01.cpp", '#include <pkg/dem/Law.hpp>\n')
    write(tmp_path, "preprocessing/dem/Shop.hpp")
    deleted = yade_sources.to_delete(tmp_path, used=("pkg/dem/Law.hpp",))
    assert deleted == ["pkg/common/Unused.cpp", "pkg/dem/Other.cpp", "preprocessing/dem/Shop_01.cpp"]
    assert yade_sources.to_delete(tmp_path, used=("pkg/dem/Other.hpp",)) == [
        "pkg/common/Unused.cpp", "pkg/dem/Geom_01.cpp", "pkg/dem/Geom_02.cpp", "pkg/dem/Law.cpp",
        "preprocessing/dem/Shop_01.cpp"]
    # Shop's split sources come with its header, and what they include with them
    assert yade_sources.to_delete(tmp_path, used=("preprocessing/dem/Shop.hpp",)) == [
        "pkg/common/Unused.cpp", "pkg/dem/Other.cpp"]


def test_a_used_header_that_is_missing_is_named(tmp_path):
    write(tmp_path, "core/Omega.cpp")
    with pytest.raises(SystemExit, match="pkg/dem/Gone.hpp is not in"):
        yade_sources.to_delete(tmp_path, used=("pkg/dem/Gone.hpp",))


def built_source_tree():
    stamp = ROOT / "build" / "yade-prefix" / ".setup-complete"
    if not stamp.exists():
        pytest.fail(f"{stamp} is missing: run `make setup` first")
    return stamp.resolve().parents[1] / "src"


def test_every_yade_header_the_project_includes_was_built_with_its_sources():
    """A plugin of the project including a YADE header whose sources were deleted would load with
    undefined symbols; the built tree must hold them all (USED names their headers)."""
    src = built_source_tree()
    included = {name for path in PROJECT_CPP for name in yade_sources.INCLUDE.findall(path.read_text())
                if name.startswith(yade_sources.PRUNED)}
    assert included, "the project's C++ includes no YADE plugin header"
    kept = yade_sources.closure([src / n for n in yade_sources.USED], src)
    for name in sorted(included):
        assert (src / name).resolve() in kept, f"{name} is included by the project but not in USED's closure"
    assert yade_sources.to_delete(src) == [], "the built tree holds sources the choice would delete"


def wrapper_names():
    """The YADE classes the project's Python names as wrapper.NAME."""
    names = set()
    for part in ("yade_scripts", "crosscheck", "benchmarks", "campaigns", "tests"):
        for path in (ROOT / part).rglob("*.py"):
            names |= set(re.findall(r"\bwrapper\.([A-Z]\w*[a-z]\w*)", path.read_text()))
    return sorted(names)


def test_the_built_yade_has_every_class_the_project_names(tmp_path):
    names = wrapper_names()
    assert {"InsertionSortCollider", "NewtonIntegrator", "Law2_ScGeom_MindlinPhys_Mindlin"} <= set(names)
    out = tmp_path / "missing.txt"
    run_yade(DRIVERS / "classes.py", out, *names)
    assert out.read_text() == "", f"not in the built YADE: {out.read_text()}"


def test_yade_python_modules_and_preprocessing_compile_at_O1_and_the_rest_as_configured(tmp_path):
    """setup/yade_light_targets.cmake, on a tree shaped like YADE's (targets at the top and in py/):
    -O1 comes after the release flags for py/'s modules and pre_dem, and nowhere else."""
    names = {"": ("yade", "pkg_dem", "pkg_common", "pre_dem"), "py/": ("wrapper", "_minieigenHP")}
    lines = ["cmake_minimum_required(VERSION 3.19)", "project(ShapedLikeYade CXX)",
             'file(WRITE "${CMAKE_BINARY_DIR}/empty.cpp" "")', "add_subdirectory(py)"]
    lines += [f'add_library({t} SHARED "${{CMAKE_BINARY_DIR}}/empty.cpp")' for t in names[""]]
    write(tmp_path, "src/CMakeLists.txt", "\n".join(lines) + "\n")
    write(tmp_path, "src/py/CMakeLists.txt", "".join(
        f'add_library({t} SHARED "${{CMAKE_BINARY_DIR}}/empty.cpp")\n' for t in names["py/"]))
    subprocess.run(["cmake", "-S", tmp_path / "src", "-B", tmp_path / "build", "-DCMAKE_BUILD_TYPE=Release",
                    f"-DCMAKE_PROJECT_INCLUDE={ROOT / 'setup' / 'yade_light_targets.cmake'}"],
                   check=True, capture_output=True)
    for folder, targets in names.items():
        for target in targets:
            flags = re.search(r"^CXX_FLAGS = (.*)$", (tmp_path / "build" / folder / "CMakeFiles" / f"{target}.dir"
                                                       / "flags.make").read_text(), re.M).group(1).split()
            levels = [f for f in flags if f.startswith("-O")]
            light = folder == "py/" or target == "pre_dem"
            assert levels == (["-O3", "-O1"] if light else ["-O3"]), f"{target}: {levels}"
