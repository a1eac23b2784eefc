"""crosscheck.lammps_run.read_dump on small LAMMPS text dumps written by hand (no LAMMPS needed)."""

import numpy as np
import pytest

from crosscheck.lammps_run import read_dump

# Three atoms, two frames: values per id (x, y, vx, vy), exact in binary so == can be used.
ATOMS = {
    0: {1: (0.5, 0.25, 1.0, -0.125), 2: (1.5, 0.75, 2.0, 0.0), 3: (2.5, 0.125, -3.0, 0.5)},
    100: {1: (0.625, 0.25, 4.0, -0.25), 2: (1.75, 0.875, 5.0, 0.0625), 3: (2.375, 0.0, -6.0, 1.0)},
}


def frame(step, columns, order, atoms=None, box="ITEM: BOX BOUNDS ff ff pp\n-0.1 3.1\n-0.1 1.1\n-0.02 0.02\n",
          count=None, before=""):
    """One frame: the atoms of ATOMS[step] in `order` of ids, with `columns` (any of id x y vx vy
    and extra ones, filled with made-up values)."""
    atoms = ATOMS[step] if atoms is None else atoms
    lines = []
    for i in order:
        x, y, vx, vy = atoms[i]
        known = {"id": i, "x": x, "y": y, "vx": vx, "vy": vy, "type": 1, "radius": 0.01, "fx": 1e3 * i,
                 "element": "Cu"}
        lines.append(" ".join(repr(known[c]) if not isinstance(known[c], str) else known[c] for c in columns))
    n = len(order) if count is None else count
    return (f"{before}ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{n}\n{box}"
            f"ITEM: ATOMS {' '.join(columns)}\n" + "\n".join(lines) + "\n")


def expected(step):
    return np.array([ATOMS[step][i] for i in (1, 2, 3)])  # rows by id, columns x y vx vy


def check(result, steps):
    got_steps, x, y, vx, vy = result
    assert list(got_steps) == steps
    for arr in (x, y, vx, vy):
        assert arr.shape == (len(steps), 3)
    for k, step in enumerate(steps):
        assert np.array_equal(np.column_stack([x[k], y[k], vx[k], vy[k]]), expected(step))


def test_plain_dump_as_the_run_writes_it(tmp_path):
    cols = ["id", "x", "y", "vx", "vy"]
    path = tmp_path / "dump.txt"
    path.write_text(frame(0, cols, [1, 2, 3]) + frame(100, cols, [1, 2, 3]))
    check(read_dump(path, 3), [0, 100])


def test_columns_by_name_in_any_order_with_extra_columns_and_unsorted_ids(tmp_path):
    cols = ["vy", "type", "x", "id", "fx", "vx", "radius", "y"]
    path = tmp_path / "dump.txt"
    path.write_text(frame(0, cols, [3, 1, 2]) + frame(100, cols, [2, 3, 1]))
    check(read_dump(path, 3), [0, 100])


def test_a_text_column_is_allowed_when_not_read(tmp_path):
    cols = ["id", "element", "x", "y", "vx", "vy"]
    path = tmp_path / "dump.txt"
    path.write_text(frame(0, cols, [2, 1, 3]) + frame(100, cols, [1, 3, 2]))
    check(read_dump(path, 3), [0, 100])


def test_units_and_time_sections_and_a_triclinic_box(tmp_path):
    """dump_modify units yes time yes: ITEM: UNITS once in the first frame, ITEM: TIME in each; a box
    with tilt factors has three numbers per line and more words on its header."""
    tilted = "ITEM: BOX BOUNDS xy xz yz pp pp pp\n-0.1 3.1 0.05\n-0.1 1.1 0.0\n-0.02 0.02 0.0\n"
    cols = ["id", "x", "y", "vx", "vy"]
    text = (frame(0, cols, [1, 2, 3], box=tilted, before="ITEM: UNITS\nsi\nITEM: TIME\n0\n")
            + frame(100, cols, [3, 2, 1], box=tilted, before="ITEM: TIME\n1.0000000000000001e-05\n"))
    path = tmp_path / "dump.txt"
    path.write_text(text)
    check(read_dump(path, 3), [0, 100])


def test_blank_trailing_lines_are_harmless(tmp_path):
    cols = ["id", "x", "y", "vx", "vy"]
    path = tmp_path / "dump.txt"
    path.write_text(frame(0, cols, [1, 2, 3]) + "\n\n")
    check(read_dump(path, 3), [0])


def test_a_truncated_last_frame_raises_naming_the_file(tmp_path):
    """A run killed while writing: the last frame announces 3 atoms and has 2 lines."""
    cols = ["id", "x", "y", "vx", "vy"]
    path = tmp_path / "killed.txt"
    last = frame(100, cols, [1, 2, 3])
    path.write_text(frame(0, cols, [1, 2, 3]) + last.rsplit("\n", 2)[0] + "\n")
    with pytest.raises(ValueError, match="killed.txt.*truncated"):
        read_dump(path, 3)


def test_a_last_line_cut_short_raises_naming_the_file(tmp_path):
    cols = ["id", "x", "y", "vx", "vy"]
    path = tmp_path / "killed.txt"
    text = frame(0, cols, [1, 2, 3]) + frame(100, cols, [1, 2, 3])
    path.write_text(text[:text.rindex(" ")])  # the last atom line lost its vy
    with pytest.raises(ValueError, match="killed.txt"):
        read_dump(path, 3)


def test_a_dump_cut_inside_the_header_raises_naming_the_file(tmp_path):
    cols = ["id", "x", "y", "vx", "vy"]
    path = tmp_path / "killed.txt"
    path.write_text(frame(0, cols, [1, 2, 3]) + "ITEM: TIMESTEP\n100\nITEM: NUMBER OF ATOMS\n3\n")
    with pytest.raises(ValueError, match="killed.txt.*truncated"):
        read_dump(path, 3)


def test_a_wrong_atom_count_raises_naming_the_file_and_the_step(tmp_path):
    cols = ["id", "x", "y", "vx", "vy"]
    path = tmp_path / "dump.txt"
    path.write_text(frame(0, cols, [1, 2, 3]) + frame(100, cols, [1, 2], count=2))
    with pytest.raises(ValueError, match=r"dump\.txt.*step 100.*2 atoms.*expected 3"):
        read_dump(path, 3)


def test_a_missing_column_raises(tmp_path):
    path = tmp_path / "dump.txt"
    path.write_text(frame(0, ["id", "x", "y", "vx"], [1, 2, 3]))
    with pytest.raises(ValueError, match="dump.txt.*vy"):
        read_dump(path, 3)


def test_a_file_without_frames_raises(tmp_path):
    path = tmp_path / "empty.txt"
    path.write_text("")
    with pytest.raises(ValueError, match="empty.txt"):
        read_dump(path, 3)
