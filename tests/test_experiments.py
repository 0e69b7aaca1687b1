"""Tests of the experiment registry, `etzd reproduce` and the report, on a short horizon."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

import etzd.batch.worker as worker_mod
from _interrupt import Interrupt
from conftest import REPRODUCTION_OPTIONS
from etzd import paper
from etzd.batch import Runner
from etzd.cli import main
from etzd.config import RunConfig
from etzd.paper import build_report

OPTIONS = REPRODUCTION_OPTIONS  # those of the shared fixture ``reproduction`` (conftest.py)
PAPER_NUMBERS = ("13080", "2.785563e-06", "2.827976e-06", "12440", "77.75%", "λ = 1000", "λ = 2000")
pytestmark = pytest.mark.xdist_group("reproduction")  # with pytest -n: one worker computes the fixture


def test_registry_covers_the_paper():
    expected = {f"fig{i}" for i in range(3, 13)} | {"table2", "table-ellipse"}
    assert expected <= set(paper.names())
    for name in paper.names():
        exp = paper.get(name)
        assert exp.section.startswith("§3") or exp.section == "Beyond the paper"
        assert exp.description and "\n" not in exp.description


@pytest.mark.parametrize("name", paper.names())
def test_every_experiment_writes_its_files(reproduction, name):
    out = reproduction.out
    summary = json.loads((out / f"{name}.json").read_text())
    assert summary["name"] == name and summary["model"]["plant"] == "pose" and summary["model"]["jacobian"] == "paper"
    assert any(f.endswith(".png") for f in summary["files"]) or name.startswith("table")
    assert any(f.endswith(".csv") for f in summary["files"])
    for f in summary["files"]:
        assert (out / f).is_file() and (out / f).stat().st_size > 0
        if f.endswith(".png"):
            assert (out / f).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_sweeps_have_the_paper_ranges(reproduction):
    s = reproduction.summaries
    assert (s["fig5"]["grid"]["max"], s["fig10"]["grid"]["max"]) == (100.0, 50.0)
    assert (s["fig6"]["grid"]["max"], s["fig11"]["grid"]["max"]) == (2000.0, 2500.0)
    assert s["fig5"]["grid"]["points"] == 3 and s["fig5"]["fixed"] == {"lambda": 50.0}
    assert set(s["fig6"]["series"]) == {"ZD", "ETZD"} and s["fig6"]["fixed"] == {"gamma": 15.0}
    full = paper.Context(reproduction.out, None)
    assert len(full.grid("fig5")) == 100 and full.grid("fig6")[:2] == [10.0, 20.0]


def test_shared_runs_are_simulated_once(reproduction):
    # fig6/fig7 and fig11/fig12 share their sweeps, fig3/fig4/table2 and fig8/fig9 their runs.
    assert reproduction.simulated == reproduction.distinct_runs
    fig6 = (reproduction.out / "fig6.csv").read_text()
    assert fig6 == (reproduction.out / "fig7.csv").read_text()


def test_report(reproduction):
    text = (reproduction.out / "report.md").read_text()
    for name in paper.names():
        assert f"### {name} " in text
    for link in re.findall(r"\]\(([^)]+)\)", text):
        assert (reproduction.out / link).is_file(), link
    for number in PAPER_NUMBERS:
        assert number in text
    for label, *_ in paper.MODEL_VARIANTS:
        assert f"ours: {label}" in text
    assert "impossible" in text and "Differences, explained" in text
    assert "Gaussian noise σ = 1e-06 m" in text
    # Generated from the numbers: our Table 2 values appear as computed.
    ours = reproduction.summaries["table2"]["ours"]["ETZD"]
    assert f"{ours['MAPE']:.4e}" in text
    assert (reproduction.out / "timings.log").is_file()
    assert build_report(reproduction.out, paper.names()).read_text() == text


def test_reproduction_is_byte_identical(reproduction, tmp_path):
    again = paper.reproduce(tmp_path, only=["table2", "fig7"], workers=1, progress=False, **OPTIONS)
    for name in ("table2.csv", "fig7.csv", "fig6.csv"):
        if (tmp_path / name).exists():
            assert (tmp_path / name).read_bytes() == (reproduction.out / name).read_bytes(), name
    assert not (tmp_path / "fig6.csv").exists()
    assert set(again.summaries) == {"table2", "fig7"}


def test_resume_reproduction(reproduction, tmp_path, monkeypatch):
    only = ["fig3", "fig5", "fig6", "fig7"]  # 1 trace + 3 + 6 runs (fig7 shares fig6's)
    real = worker_mod.simulate_one
    monkeypatch.setattr(worker_mod, "simulate_one", Interrupt(real, limit=4))
    with pytest.raises(KeyboardInterrupt):
        paper.reproduce(tmp_path, only=only, workers=1, progress=False, **OPTIONS)
    assert len(list((tmp_path / "runs").glob("*.json"))) == 4
    assert not list(tmp_path.rglob("*.tmp"))
    counter = Interrupt(real)
    monkeypatch.setattr(worker_mod, "simulate_one", counter)
    resumed = paper.reproduce(tmp_path, only=only, workers=1, progress=False, resume=True, **OPTIONS)
    assert counter.calls == resumed.simulated == 10 - 4 and resumed.recalled == 4
    for name in ("fig3.csv", "fig5.csv", "fig6.csv", "fig7.csv"):
        assert (tmp_path / name).read_bytes() == (reproduction.out / name).read_bytes(), name
    again = paper.reproduce(tmp_path, only=only, workers=2, progress=False, resume=True, **OPTIONS)
    assert again.simulated == 0 and again.recalled == 10 and counter.calls == 6


def test_lag_analysis_on_a_zd_run():
    runner = Runner(None, workers=1, progress=False)
    zd = runner.trace(RunConfig("rhomboid", "ZD", 50.0, duration=1.0))
    lag = paper.lag_analysis(zd, 15.0)
    assert 0.5 < lag["lag_ratio_median"] < 1.5
    assert lag["J_positive_fraction"] > 0.9
    assert np.isfinite(lag["lag_ratio_p05"])


def test_cli_reproduce_list(capsys):
    assert main(["reproduce", "--list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines] == paper.names()
    assert all("§3" in line or "Beyond the paper" in line for line in lines)


def test_cli_reproduce_only(tmp_path, capsys):
    code = main(
        [
            "reproduce",
            "--out",
            str(tmp_path),
            "--only",
            "table-ellipse",
            "--duration",
            "0.1",
            "--points",
            "2",
            "--formats",
            "png",
            "--workers",
            "1",
        ]
    )
    assert code == 0
    assert "1 experiments" in capsys.readouterr().out
    assert (tmp_path / "table-ellipse.csv").is_file() and (tmp_path / "report.md").is_file()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--only", "fig99"], "unknown experiment 'fig99'"),
        (["--only", ","], "--only"),
        (["--points", "0"], "positive integer"),
        (["--formats", "gif"], "png, svg, pdf"),
        (["--duration", "-1"], "duration"),
        (["--plant", "mujoco2"], "unknown plant 'mujoco2'"),
    ],
)
def test_cli_reproduce_bad_input(tmp_path, capsys, argv, message):
    try:
        code = main(["reproduce", "--out", str(tmp_path / "out"), "--workers", "1", *argv])
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err
    assert code != 0 and len(err.strip().splitlines()) == 1 and message in err


def test_cli_reproduce_needs_out(capsys):
    assert main(["reproduce"]) != 0
    assert "--out is required" in capsys.readouterr().err
