"""The command lines' bad input and full disk: yade_scripts/run.py's options held to their types
(read without YADE: the scene's modules get a stand-in `yade`, unused before the options are read),
and run.py, `python3 -m postprocess` and `python3 -m campaigns.grid` ending a write that found no
room with one line naming the file, exit status 1."""

import errno
import importlib
import os
import sys
import types
from unittest import mock

import pytest

from protocol.rules import EXIT_BAD_INPUT
from protocol.store import atomic_write_text


@pytest.fixture
def run_py(monkeypatch):
    """yade_scripts/run.py as a module, its YADE a stand-in; the modules it loaded are dropped after."""
    fake = types.ModuleType("yade")
    fake.__getattr__ = lambda name: mock.MagicMock(name=f"yade.{name}")
    monkeypatch.setitem(sys.modules, "yade", fake)
    before = set(sys.modules)
    yield importlib.import_module("yade_scripts.run")
    for name in set(sys.modules) - before:
        if name.startswith("yade_scripts"):  # they hold the stand-in
            del sys.modules[name]


def refusal(run_py, capsys, *argv) -> str:
    with pytest.raises(SystemExit) as stop:
        run_py.parse(list(argv))
    out, err = capsys.readouterr()
    assert stop.value.code == EXIT_BAD_INPUT and out == "" and err.count("\n") == 1
    return err


@pytest.mark.parametrize("argv, option", [
    (["--seed", "1.5"], "--seed"), (["--seed", "-1"], "--seed"), (["--seed", "True"], "--seed"),
    (["--n_granules", "1.5"], "--n_granules"), (["--n_granules", "275.0"], "--n_granules"),
    (["--width", "nan"], "--width"), (["--P0", "inf"], "--P0"), (["--u_p", "5", "nan"], "--u_p"),
    (["--dt", "True"], "--dt"),
])
def test_run_refuses_an_option_of_the_wrong_type_in_one_line(run_py, capsys, argv, option):
    err = refusal(run_py, capsys, *argv)
    assert err.startswith(f"run: bad input: argument {option}: expected ") and repr(argv[-1]) in err


def test_run_takes_the_options_of_the_right_type(run_py):
    a = run_py.parse(["--seed", "0", "--n_granules", "275", "--P0", "1e5", "--u_p", "5", "20", "--free_rotations"])
    assert (a.seed, a.n_granules, a.P0, a.u_p, a.free_rotations) == (0, 275, 1e5, [5.0, 20.0], [True])
    assert type(a.seed) is int and type(a.P0) is float


def test_a_yade_batch_table_is_held_to_the_same_types(run_py, capsys):
    """yade-batch evaluates the table's cells: a seed of 1.5 arrived as the float 1.5."""
    assert run_py._from_table("seed", 3) == 3 and run_py._from_table("P0", 100000) == 1e5
    assert run_py._from_table("free_rotations", False) is False and run_py._from_table("law", "brake") == "brake"
    for name, value in (("seed", 1.5), ("n_granules", True), ("width", float("nan")), ("free_rotations", 2)):
        with pytest.raises(SystemExit) as stop:
            run_py._from_table(name, value)
        err = capsys.readouterr().err
        assert stop.value.code == EXIT_BAD_INPUT and err.startswith(f"run: bad input: {name}: expected ")


def no_space():
    return OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def raising(error):
    def writer(*args):
        raise error
    return writer


def test_run_on_a_full_disk_ends_with_one_line_and_status_1(run_py, monkeypatch, capsys, tmp_path):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(os, "fsync", raising(no_space()))

    def writes_a_summary(a):  # as impact.py's atomic_write_json of summary.json would
        atomic_write_text(tmp_path / "runs" / "KEY" / "summary.json", "{}")

    monkeypatch.setattr(run_py, "main", writes_a_summary)
    assert run_py.cli(["--runs", str(tmp_path / "runs")]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert err.startswith("run: runs/KEY/summary.json: no space left on device (") and err.count("\n") == 1

    # a write to an open file (log.txt, a print) names no file: the runs directory is named
    monkeypatch.setattr(run_py, "main", raising(no_space()))
    assert run_py.cli(["--runs", "elsewhere/runs"]) == EXIT_BAD_INPUT
    assert capsys.readouterr().err.startswith("run: elsewhere/runs: no space left on device (")


def test_run_leaves_other_errors_as_they_are(run_py, monkeypatch):
    monkeypatch.setattr(run_py, "main", raising(PermissionError(errno.EACCES, "denied")))
    with pytest.raises(PermissionError):
        run_py.cli([])


def test_postprocess_on_a_full_disk_ends_with_one_line_and_status_1(monkeypatch, capsys, tmp_path):
    from postprocess import __main__ as postprocess
    from postprocess.campaign import summary

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(os, "fsync", raising(no_space()))

    def summarise(campaign, runs, states, out, jobs):  # its first write: the summary table
        atomic_write_text(out / "summary.csv", "P0,u_p\n")

    monkeypatch.setattr(summary, "summarise", summarise)
    assert postprocess.cli(["summary", "smoke", "--out", "results/smoke"]) == 1
    out, err = capsys.readouterr()
    assert out == "" and err.startswith("postprocess: results/smoke/summary.csv: no space left on device (")
    assert err.count("\n") == 1


def test_postprocess_names_a_bad_campaign_file_in_one_line(capsys, tmp_path):
    from postprocess import __main__ as postprocess

    bad = tmp_path / "bad.toml"
    bad.write_text('P0 = [1e5]\nu_p = [1.0]\nlaw = ["brake"]\nseed = [1.5]\n')
    assert postprocess.cli(["summary", str(bad)]) == 1
    assert capsys.readouterr().err == f"postprocess: {bad}: 'seed' must be an integer >= 0, got 1.5\n"


def test_campaign_rules_on_a_full_disk_end_with_one_line(monkeypatch, capsys, tmp_path):
    from campaigns import grid

    monkeypatch.setattr(grid, "WORK", tmp_path)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(os, "fsync", raising(no_space()))
    assert grid.main(["make", "smoke"]) == 1
    out, err = capsys.readouterr()
    assert out == "" and err.startswith("campaign: build/campaigns/smoke/") and err.count("\n") == 1
    assert "no space left on device (" in err
    assert not any(p.is_file() for p in (tmp_path / "build").rglob("*"))  # no request, no rules half-written
