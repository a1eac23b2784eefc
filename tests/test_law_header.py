"""contact_law/brake_law.hpp, the law's arithmetic that the YADE plugin and the LAMMPS sub-model share,
compiled alone (the C++ standard library only, no engine) into tests/brake_law_history.cpp and
checked against the numpy twin: a prescribed history on a pair and on a wall, and the refusals."""

import math
import subprocess

import numpy as np
import pytest

from conftest import ROOT
from contact_law import Material, Pair

BRASS = Material.brass260()
R_SMALL = 0.01
#: load to 20 d_y, unload to 8, reload past the old maximum to 35, separate, touch again to 10, unload to 3
KNOTS = (0.0, 20.0, 8.0, 35.0, 14.0, -2.0, 10.0, 3.0)


@pytest.fixture(scope="module")
def program(tmp_path_factory):
    """The history driver, built with warnings on: the header must compile cleanly with no engine."""
    exe = tmp_path_factory.mktemp("brake_law") / "brake_law_history"
    proc = subprocess.run(["/usr/bin/c++", "-std=c++17", "-O2", "-Wall", "-Wextra", "-pedantic",
                           f"-I{ROOT / 'contact_law'}", str(ROOT / "tests" / "brake_law_history.cpp"), "-o", str(exe)],
                          capture_output=True, text=True)
    assert proc.returncode == 0 and not proc.stderr, proc.stderr
    return exe


def run(program, overlaps, R_2, material=BRASS, check=True):
    fields = [material.young, material.poisson, material.sigma_y, material.n, material.p0]
    text = " ".join(map(repr, 2 * fields + [R_SMALL, R_2])) + "\n" + "\n".join(map(repr, overlaps)) + "\n"
    proc = subprocess.run([str(program)], input=text, capture_output=True, text=True)
    if check:
        assert proc.returncode == 0, proc.stdout + proc.stderr
        return np.loadtxt(proc.stdout.splitlines(), ndmin=2).T
    return proc


@pytest.mark.parametrize("R_2", [R_SMALL, math.inf], ids=["pair", "wall"])
def test_prescribed_history_gives_the_numpy_forces_and_energies(program, R_2):
    pair = Pair.of(BRASS, R_SMALL, R_2)
    d = np.concatenate([np.linspace(a, b, 400, endpoint=False) for a, b in zip(KNOTS[:-1], KNOTS[1:])])[1:] * pair.d_y
    F, E_p, U = run(program, d, R_2)
    F_ref = pair.force(d)
    assert np.max(np.abs(F - F_ref)) <= 1e-9 * F_ref.max()
    # E_p of both contacts (the first kept after it separates) against quadrature of the virgin curve
    separation = np.argmax(d <= 0)
    E_first, E_second = pair.plastic_energy(d[:separation].max()), pair.plastic_energy(d[separation:].max())
    assert E_first > 0 and E_p[separation] == E_p[separation - 1] == pytest.approx(E_first, rel=1e-6)
    assert E_p[-1] == pytest.approx(E_first + E_second, rel=1e-6)
    assert np.all(np.diff(E_p) >= 0)
    # U: 2/5 F (d - d_R) on the first contact's unloading branch
    d_max = np.maximum.accumulate(d[:separation])
    assert np.allclose(U[:separation], pair.elastic_energy(d[:separation], d_max), rtol=1e-9, atol=1e-12 * U.max())


P0_MIN = BRASS.sigma_y / (3 * math.sqrt(0.3842))


@pytest.mark.parametrize("field, value", [
    ("young", 0.0), ("young", 1e-300), ("poisson", 0.5), ("poisson", math.nextafter(0.5, 0)), ("poisson", -1.0),
    ("sigma_y", 0.0), ("n", math.nextafter(2.0, 0)), ("n", 2.0), ("p0", P0_MIN), ("p0", math.nextafter(P0_MIN, math.inf))])
def test_the_header_refuses_what_the_numpy_law_refuses_in_its_words(program, field, value):
    """At each bound of each constant: refused by both or by neither, the refusal naming the field,
    its value to the bit and, for p0, the same bound (6 digits)."""
    values = {**BRASS.as_dict(), field: value}
    try:
        Material(**values)
        numpy_refusal = None
    except ValueError as error:
        numpy_refusal = str(error)
    proc = run(program, [1e-6], R_SMALL, material=_Fields(values), check=False)
    assert (proc.returncode == 1) == (numpy_refusal is not None), (proc.stdout, numpy_refusal)
    if numpy_refusal is None:
        return
    assert proc.stdout.startswith(f"refused: {field} ") and float(proc.stdout.split(", got ")[1]) == value
    if field == "p0":
        bound = f"= {P0_MIN:.6g} Pa"
        assert bound in proc.stdout and bound in numpy_refusal


class _Fields:
    """A material's fields without the numpy law's checks, to hand an invalid one to the driver."""

    def __init__(self, values):
        self.__dict__.update(values)
