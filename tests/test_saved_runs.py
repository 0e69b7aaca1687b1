"""A saved run names its inputs unambiguously: its files by absolute path and by content, so that
``etzd animate`` from another folder re-runs the same file, and an edited file is refused, not
silently another run; a run JSON nested too deeply is one line."""

from __future__ import annotations

import json

import pytest

from _fuzz_kinds import covered
from etzd.cli import main
from etzd.errors import ConfigError


def _csv(path, scale=1.0):
    rows = "".join(f"{0.1 * k:g},{0.001 * k * scale:g},0,0,0,0,0\n" for k in range(6))
    path.write_text("t,x,y,z,phi,theta,psi\n" + rows)


@pytest.fixture
def saved(tmp_path, monkeypatch):
    """``etzd run --task path.csv --out saved`` run from ``tmp_path/here`` with a relative task path."""
    here = tmp_path / "here"
    here.mkdir()
    _csv(here / "path.csv")
    monkeypatch.chdir(here)
    assert main(["run", "--task", "path.csv", "--controller", "zd", "--lambda", "50", "--out", "saved", "--quiet"]) == 0
    (record,) = [p for p in (here / "saved").glob("*.json")]
    return here, record


def test_a_saved_run_names_its_task_by_absolute_path_and_content(saved):
    from etzd._cli.commands import _run_from_file

    here, record = saved
    data = json.loads(record.read_text())
    assert data["config"]["task"] == str(here / "path.csv")
    assert data["inputs"]["task"].startswith("csv:")
    config = _run_from_file(str(record))
    assert config.task == str(here / "path.csv")


def test_an_edited_task_file_is_refused(saved, tmp_path, monkeypatch, capsys):
    here, record = saved
    _csv(here / "path.csv", scale=2.0)
    monkeypatch.chdir(tmp_path)  # another folder: the absolute path still names the file
    capsys.readouterr()
    assert main(["animate", str(record), "--out", str(tmp_path / "a.gif")]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "has changed since the run was saved" in err and "path.csv" in err
    assert not (tmp_path / "a.gif").exists()
    covered("animate: a task file edited since the run was saved")


def test_a_deeply_nested_run_json_is_one_line(tmp_path):
    from etzd._cli.commands import _run_from_file

    path = tmp_path / "deep.json"
    path.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(ConfigError, match="nested too deeply to be a run's JSON"):
        _run_from_file(str(path))
    covered("run JSON nested 100 000 deep")
