"""Tests of the Pareto study: the front, ``etzd pareto`` and the registered experiment."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from etzd import paper
from etzd.cli import main
from etzd.studies.pareto import (
    HOLDS,
    PARETO_COLUMNS,
    best_configuration,
    pareto_configs,
    pareto_front,
    trigger_settings,
)

TINY = ["--points", "1", "--duration", "0.2", "--workers", "2", "--quiet"]
#: with pytest -n: one worker, so that the module's fixture (a small Pareto study) is computed once
pytestmark = pytest.mark.xdist_group("pareto")


def test_front_of_a_hand_made_set():
    costs = np.array(
        [
            [1.0, 10.0],  # on the front: fewest updates
            [2.0, 5.0],  # on the front
            [3.0, 5.0],  # dominated by [2, 5] (equal MAPE, more updates)
            [4.0, 1.0],  # on the front: lowest MAPE
            [5.0, 6.0],  # dominated by [2, 5]
            [2.0, 5.0],  # equal to a front point: kept too
            [10.0, 1.0],  # dominated by [4, 1]
        ]
    )
    assert pareto_front(costs).tolist() == [True, True, False, True, False, True, False]
    assert pareto_front(np.array([[1.0, 1.0]])).tolist() == [True]
    assert pareto_front(np.zeros((0, 2))).tolist() == []


def test_front_is_the_brute_force_one():
    rng = np.random.default_rng(0)
    costs = rng.integers(0, 6, size=(60, 2)).astype(float)
    expected = [not any(np.all(other <= point) and np.any(other < point) for other in costs) for point in costs]
    assert pareto_front(costs).tolist() == expected


def test_grid_and_best_configuration():
    full = trigger_settings()
    assert len(full) == 120 and len(trigger_settings(2)) == 24
    assert len(pareto_configs("rhomboid")) == 1 + 3 * 120
    rows = [
        {"actuator": "feedforward", "error": None, "MAPE_ratio": 1.4, "update_count": 300, "bytes_sent": 9, "MAPE": 2.0,
         "update_ratio": 300 / 16000},
        {"actuator": "feedforward", "error": None, "MAPE_ratio": 1.6, "update_count": 100, "bytes_sent": 9, "MAPE": 3.0,
         "update_ratio": 100 / 16000},
        {"actuator": "zoh", "error": None, "MAPE_ratio": 1.0, "update_count": 50, "bytes_sent": 9, "MAPE": 1.0,
         "update_ratio": 50 / 16000},
    ]  # fmt: skip
    best = best_configuration(rows, ("feedforward",), 0.02, 1.5)
    assert best["update_count"] == 300 and best["met"]
    assert not best_configuration(rows, ("feedforward",), 0.01, 1.5)["met"]
    assert best_configuration(rows, ("foh",), 0.05, 2.0) is None


@pytest.fixture(scope="module")
def tiny_pareto(tmp_path_factory):
    out = tmp_path_factory.mktemp("pareto")
    assert main(["pareto", "--task", "rhomboid", "--out", str(out), *TINY]) == 0
    return out


def test_cli_writes_csv_json_png(tiny_pareto):
    with open(tiny_pareto / "pareto-rhomboid.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert tuple(rows[0]) == PARETO_COLUMNS
    assert len(rows) == len(trigger_settings(1)) * len(HOLDS)
    assert {r["actuator"] for r in rows} == set(HOLDS) and all(r["error"] == "" for r in rows)
    summary = json.loads((tiny_pareto / "pareto-rhomboid.json").read_text())
    assert summary["reference"]["update_count"] == 400  # ZD: every sample of 0.2 s
    assert summary["front_updates"] and summary["front_bytes"]
    on_front = [r for r in rows if r["front_updates"] == "1"]
    assert len(on_front) == len(summary["front_updates"])
    assert set(summary["targets"]) == {"feedforward", "zoh/foh"}
    assert (tiny_pareto / "pareto-rhomboid.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_is_deterministic_and_resumable(tiny_pareto, tmp_path, capsys):
    first = (tiny_pareto / "pareto-rhomboid.csv").read_bytes()
    assert main(["pareto", "--task", "rhomboid", "--out", str(tmp_path), *TINY]) == 0
    assert (tmp_path / "pareto-rhomboid.csv").read_bytes() == first
    argv = ["pareto", "--task", "rhomboid", "--out", str(tiny_pareto), *TINY[:-1], "--resume"]
    capsys.readouterr()
    assert main(argv) == 0
    runs = 1 + len(trigger_settings(1)) * len(HOLDS)
    assert f"{runs} runs (0 simulated, {runs} resumed)" in capsys.readouterr().out
    assert (tiny_pareto / "pareto-rhomboid.csv").read_bytes() == first


def test_cli_noisy_variant(tmp_path):
    argv = ["pareto", "--task", "ellipse", "--out", str(tmp_path), "--position-std", "1e-6", *TINY]
    assert main(argv) == 0
    summary = json.loads((tmp_path / "pareto-ellipse-noisy.json").read_text())
    assert summary["model"]["sensor"]["position_std"] == 1e-6 and summary["model"]["sensor"]["twist"] == "difference"


def test_cli_rejects_bad_options(tmp_path, capsys):
    assert main(["pareto", "--task", "rhomboid", "--out", str(tmp_path), "--position-std", "-1", *TINY]) == 2
    assert "error" in capsys.readouterr().err


def test_registry_experiment_on_a_short_horizon(tmp_path):
    summary = paper.run("pareto", tmp_path, workers=2, progress=False, duration=0.2, points=1, formats=("png",))
    assert summary["section"] == "Beyond the paper"
    studies = summary["studies"]
    assert [(s["task"], s["sensor"] is None) for s in studies] == [
        ("rhomboid", True), ("rhomboid", False), ("ellipse", True), ("ellipse", False)
    ]  # fmt: skip
    for f in summary["files"]:
        assert (tmp_path / f).is_file()
    assert sum(f.endswith(".png") for f in summary["files"]) == 4
    text = paper.get("pareto").render(summary)
    assert "### pareto — Beyond the paper" in text and "delay 2, loss 0.1" in text and "noisy sensor" in text
