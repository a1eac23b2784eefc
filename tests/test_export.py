"""A run exported for OVITO (extended XYZ) and ParaView (VTK, .pvd series), read back by an
independent parser and by meshio, against what the run directory holds: positions, velocities,
kinetic energies, contact forces, frame count and times."""

import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from conftest import ROOT, YADE
from test_channel import P0, run, summary_of



@pytest.fixture(scope="module")
def viewable_run(tmp_path_factory):
    """A Brake impact at 10 m/s on the small channel of tests/test_channel.py, recording every
    2e-5 s (57 records, contacts at every tenth). Kept in one directory of the session, so that
    tests/test_movie.py reuses the run (yade_scripts/run.py reuses a finished run)."""
    if not YADE.exists():
        pytest.fail("bin/yade is missing: run `make setup`")
    work = tmp_path_factory.getbasetemp() / "viewable-run"
    proc = run(["--law", "brake", "--P0", P0, "--u_p", 10, "--dt", 1e-7, "--record_interval", 2e-5,
                "--far_zone", 0.1], work)
    run_dir = work / "runs" / summary_of(proc)["key"]
    with np.load(run_dir / "series.npz") as s:
        return run_dir, {k: s[k] for k in s.files}


def export(run_dir, to, out, *extra):
    """The command line, as a user runs it."""
    proc = subprocess.run([sys.executable, "-m", "postprocess", "export", str(run_dir), "--to", to,
                           "--out", str(out), *extra], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return proc


def read_extxyz(path):
    """Frames of an extended-XYZ file: (header key=value dict, {column: array}) each. Parses the
    Properties spec itself (name:type:count), so it checks what the writer declares."""
    frames = []
    with open(path) as f:
        while line := f.readline():
            n = int(line)
            header = dict(_pairs(f.readline()))
            rows = [f.readline().split() for _ in range(n)]
            spec = header["Properties"].split(":")
            columns, at = {}, 0
            for name, kind, count in zip(spec[0::3], spec[1::3], map(int, spec[2::3])):
                cast = {"R": float, "I": int, "S": str}[kind]
                values = np.array([[cast(r[at + k]) for k in range(count)] for r in rows])
                columns[name] = values[:, 0] if count == 1 else values
                at += count
            assert all(len(r) == at for r in rows), "every row has the declared columns"
            frames.append((header, columns))
    return frames


def _pairs(line):
    """key=value and key="quoted value" pairs of an extended-XYZ comment line."""
    rest = line.strip()
    while rest:
        key, rest = rest.split("=", 1)
        if rest.startswith('"'):
            value, rest = rest[1:].split('"', 1)
        else:
            value, _, rest = rest.partition(" ")
        yield key.strip(), value
        rest = rest.strip()


def contact_frames(series):
    return np.unique(series["snapshot_frame"]).astype(int)


def snapshot(series, frame):
    rows = series["snapshot_frame"] == frame
    return {k: series[f"snapshot_{k}"][rows] for k in ("id1", "id2", "F", "yielded")}


def wall_push(series, frame):
    """The total force the walls exert on the granules at a contact frame (N), from the recorded
    contacts: F along each wall's inward normal (the pairs' forces cancel in the sum)."""
    normals = {0: (1, 0), 1: (-1, 0), 2: (0, 1), 3: (0, -1)}
    c = snapshot(series, frame)
    total = np.zeros(2)
    for id1, id2, F in zip(c["id1"], c["id2"], c["F"]):
        if min(id1, id2) < 4:
            total += F * np.asarray(normals[min(id1, id2)])
    return total


@pytest.fixture(scope="module")
def ovito(viewable_run, tmp_path_factory):
    """(every record, the records with forces), as read back."""
    run_dir, _ = viewable_run
    out = tmp_path_factory.mktemp("ovito")
    export(run_dir, "ovito", out)
    assert sorted(p.name for p in out.iterdir()) == [f"{run_dir.name}.extxyz", f"{run_dir.name}.forces.extxyz"]
    return read_extxyz(out / f"{run_dir.name}.extxyz"), read_extxyz(out / f"{run_dir.name}.forces.extxyz")


@pytest.fixture(scope="module")
def extxyz(ovito):
    return ovito[0]


@pytest.fixture(scope="module")
def vtk(viewable_run, tmp_path_factory):
    run_dir, _ = viewable_run
    out = tmp_path_factory.mktemp("vtk")
    proc = export(run_dir, "vtk", out)
    return out, proc


def test_extxyz_has_every_record_at_its_time(viewable_run, extxyz):
    _, s = viewable_run
    assert len(s["t"]) > 20 and len(extxyz) == len(s["t"])
    for frame, (header, _) in enumerate(extxyz):
        assert float(header["Time"]) == pytest.approx(s["t"][frame], rel=1e-12, abs=1e-15)
        assert int(header["step"]) == s["step"][frame] and int(header["record"]) == frame
        origin = [float(v) for v in header["Origin"].split()]
        assert origin[0] == pytest.approx(s["x_piston"][frame], rel=1e-12)  # the cell starts at the piston
    times = [float(h["Time"]) for h, _ in extxyz]
    assert np.all(np.diff(times) > 0)


def test_extxyz_gives_the_recorded_granules(viewable_run, extxyz):
    _, s = viewable_run
    for frame, (_, c) in enumerate(extxyz):
        assert np.array_equal(c["id"], np.arange(len(s["radius"])) + 4)
        np.testing.assert_allclose(c["pos"][:, 0], s["x"][frame], rtol=1e-9)
        np.testing.assert_allclose(c["pos"][:, 1], s["y"][frame], rtol=1e-9)
        assert np.all(c["pos"][:, 2] == 0)
        np.testing.assert_allclose(c["velo"][:, :2], np.column_stack([s["vx"][frame], s["vy"][frame]]),
                                   rtol=1e-9, atol=1e-15)
        np.testing.assert_allclose(c["radius"], s["radius"], rtol=1e-9)
        ke = 0.5 * s["mass"] * (s["vx"][frame] ** 2 + s["vy"][frame] ** 2)
        np.testing.assert_allclose(c["kinetic_energy"], ke, rtol=1e-9, atol=1e-300)
    # the shock moved the granules: the last frame is not the first
    assert np.abs(extxyz[-1][1]["velo"][:, 0]).max() > 5
    # the sum of the granules' KE is the run's KE
    for frame in (0, len(extxyz) // 2, len(extxyz) - 1):
        assert extxyz[frame][1]["kinetic_energy"].sum() == pytest.approx(s["KE"][frame], rel=1e-9)


def test_extxyz_forces_at_the_records_that_kept_contacts(viewable_run, ovito):
    _, s = viewable_run
    every, forces = ovito
    kept = contact_frames(s)
    assert len(kept) >= 5
    assert not any("force" in c for _, c in every)  # one set of columns per file, as OVITO wants
    assert [int(h["record"]) for h, _ in forces] == kept.tolist()
    assert [float(h["Time"]) for h, _ in forces] == pytest.approx(s["t"][kept].tolist(), rel=1e-12, abs=1e-15)
    for (_, c), frame in zip(forces, kept):  # the other columns as in the file of every record
        for name in ("id", "pos", "velo", "kinetic_energy"):
            assert np.array_equal(c[name], every[frame][1][name])
    for (_, c), frame in list(zip(forces, kept))[1:]:  # (record 0, before the first step: no piston force)
        force = c["force"]
        # the pairs' forces cancel: the granules' total is what the walls push, per the contacts
        np.testing.assert_allclose(force[:, :2].sum(axis=0), wall_push(s, frame), rtol=1e-6,
                                   atol=1e-6 * s["F_piston"][frame])
        # one granule's force, summed here contact by contact
        c = snapshot(s, frame)
        pos = np.column_stack([s["x"][frame], s["y"][frame]])
        ids = np.r_[c["id1"], c["id2"]]
        i = int(np.bincount(ids[ids >= 4]).argmax())  # the granule with most contacts
        expected = np.zeros(2)
        for id1, id2, F in zip(c["id1"], c["id2"], c["F"]):
            if i in (id1, id2) and min(id1, id2) >= 4:
                other = id2 if id1 == i else id1
                d = pos[i - 4] - pos[other - 4]
                expected += F * d / np.linalg.norm(d)
            elif i in (id1, id2):
                expected += F * np.asarray({0: (1, 0), 1: (-1, 0), 2: (0, 1), 3: (0, -1)}[min(id1, id2)])
        np.testing.assert_allclose(force[i - 4, :2], expected, rtol=1e-6, atol=1e-9 * np.abs(c["F"]).max())


def test_extxyz_every_nth_record(viewable_run, tmp_path):
    run_dir, s = viewable_run
    export(run_dir, "ovito", tmp_path, "--every", "10")
    frames = read_extxyz(tmp_path / f"{run_dir.name}.extxyz")
    expected = sorted(set(range(0, len(s["t"]), 10)) | {len(s["t"]) - 1})
    assert [int(h["record"]) for h, _ in frames] == expected
    assert [float(h["Time"]) for h, _ in frames] == pytest.approx(s["t"][expected].tolist(), rel=1e-12, abs=1e-15)
    forces = read_extxyz(tmp_path / f"{run_dir.name}.forces.extxyz")  # every record that kept contacts still
    assert [int(h["record"]) for h, _ in forces] == contact_frames(s).tolist()


def pvd_entries(path):
    return [(float(d.get("timestep")), d.get("file")) for d in ET.parse(path).getroot().iter("DataSet")]


def test_vtk_granules_series_gives_the_records(viewable_run, vtk):
    meshio = pytest.importorskip("meshio", reason="python3-meshio (setup/debian-packages.txt) is missing")
    _, s = viewable_run
    out, _ = vtk
    entries = pvd_entries(out / "granules.pvd")
    assert len(entries) == len(s["t"])
    assert [t for t, _ in entries] == s["t"].tolist()  # every frame's time, exactly
    kept = set(contact_frames(s).tolist())
    for frame, (t, name) in enumerate(entries):
        mesh = meshio.read(out / name)
        assert mesh.field_data["TimeValue"][0] == t
        assert np.array_equal(mesh.points, np.column_stack([s["x"][frame], s["y"][frame], np.zeros(len(s["radius"]))]))
        assert np.array_equal(mesh.point_data["velocity"][:, :2], np.column_stack([s["vx"][frame], s["vy"][frame]]))
        assert np.array_equal(mesh.point_data["radius"], s["radius"])
        assert np.array_equal(mesh.point_data["id"], np.arange(len(s["radius"])) + 4)
        assert mesh.point_data["kinetic_energy"].sum() == pytest.approx(s["KE"][frame], rel=1e-12)
        assert ("force" in mesh.point_data) == (frame in kept)


def test_vtk_contacts_are_lines_carrying_the_recorded_forces(viewable_run, vtk):
    meshio = pytest.importorskip("meshio", reason="python3-meshio (setup/debian-packages.txt) is missing")
    _, s = viewable_run
    out, proc = vtk
    entries = pvd_entries(out / "contacts.pvd")
    kept = contact_frames(s)
    assert [t for t, _ in entries] == s["t"][kept].tolist()
    for frame, (_, name) in zip(kept, entries):
        mesh = meshio.read(out / name)
        c = snapshot(s, frame)
        lines = mesh.cells_dict["line"]
        assert len(lines) == len(c["F"]) > 100
        assert np.array_equal(mesh.cell_data["F"][0], c["F"])
        assert np.array_equal(mesh.cell_data["yielded"][0].astype(bool), c["yielded"])
        assert np.array_equal(mesh.cell_data["id1"][0], c["id1"])
        assert np.array_equal(mesh.cell_data["id2"][0], c["id2"])
        wall = np.minimum(c["id1"], c["id2"]) < 4
        assert np.array_equal(mesh.cell_data["wall"][0].astype(bool), wall)
        # a line between granules joins their centres
        pos = np.column_stack([s["x"][frame], s["y"][frame]])
        pair = ~wall
        np.testing.assert_array_equal(mesh.points[lines[pair, 0], :2], pos[c["id1"][pair] - 4])
        np.testing.assert_array_equal(mesh.points[lines[pair, 1], :2], pos[c["id2"][pair] - 4])
        if frame > 0:  # the piston's contacts carry the recorded piston force
            on_piston = np.minimum(c["id1"], c["id2"]) == 0
            assert mesh.cell_data["F"][0][on_piston].sum() == pytest.approx(s["F_piston"][frame], rel=1e-6)
    assert c["yielded"].any() and not c["yielded"].all()
    assert "granules.pvd" in proc.stdout and "contacts.pvd" in proc.stdout
