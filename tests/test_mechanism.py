"""The paper-mechanism experiment: its metric, its verdict, and that it is deterministic and resumable."""

from __future__ import annotations

import json
import math
from dataclasses import fields

import pytest

from conftest import REPRODUCTION_OPTIONS
from etzd import RunConfig, paper
from etzd.paper import mechanism as M

OPTIONS = REPRODUCTION_OPTIONS  # those of the shared fixture ``reproduction`` (conftest.py)
pytestmark = pytest.mark.xdist_group("reproduction")  # with pytest -n: one worker computes the fixture
GRID_END = {"rhomboid": 2000.0, "ellipse": 2500.0}


def _paper_numbers(**change) -> dict:
    """Numbers that are the paper's exactly, with ``change`` applied."""
    numbers = {
        "failed": None,
        "counts": {"rhomboid": 13080, "ellipse": 12440},
        "shares": {"rhomboid": 13080 / 16000, "ellipse": 12440 / 16000},
        "table2": {"ETZD": {"MAPE": 1e-6, "MAOE": 1e-6}},
        "ellipse": {"MAPE": 1e-6, "MAOE": 1e-6},
        "sweeps": {"rhomboid": {"interior_minimum": 1000.0}, "ellipse": {"interior_minimum": 2000.0}},
    }
    for key, value in change.items():
        numbers[key] = value
    return numbers


def test_distance_is_zero_at_the_paper_and_adds_its_three_parts():
    assert M.distance(_paper_numbers(), GRID_END) == {"counts": 0.0, "bounds": 0.0, "lambda": 0.0, "total": 0.0}
    # 10% too many rhomboid updates, 5% too few on the ellipse: 0.15, in units of 10%
    shares = {"rhomboid": 1.1 * 13080 / 16000, "ellipse": 0.95 * 12440 / 16000}
    assert M.distance(_paper_numbers(shares=shares), GRID_END)["counts"] == pytest.approx(1.5, abs=1e-12)
    # the ellipse's orientation bound (1.5e-6) exceeded tenfold: one decade; a bound met counts nothing
    d = M.distance(_paper_numbers(ellipse={"MAPE": 2.9e-6, "MAOE": 1.5e-5}), GRID_END)
    assert d["bounds"] == pytest.approx(1.0, abs=1e-12) and d["total"] == pytest.approx(1.0, abs=1e-12)
    # no interior minimum on the rhomboid (1), the ellipse's at 1500 instead of 2000: 500 / 2500
    sweeps = {"rhomboid": {"interior_minimum": None}, "ellipse": {"interior_minimum": 1500.0}}
    assert M.distance(_paper_numbers(sweeps=sweeps), GRID_END)["lambda"] == pytest.approx(1.2, abs=1e-12)
    assert M.distance(_paper_numbers(failed="stopped"), GRID_END)["total"] is None


def test_interior_minimum():
    lams = [1.0, 2.0, 3.0, 4.0]
    assert M.interior_minimum(lams, [10, 7, 8, 9], 100) == 2.0
    assert M.interior_minimum(lams, [10, 9, 8, 7], 100) is None  # at the end of the grid
    assert M.interior_minimum(lams, [7, 9, 8, 9], 100) is None  # at the start
    assert M.interior_minimum(lams, [9, 7, 7, 7], 100) is None  # the end ties the minimum
    assert M.interior_minimum(lams, [9, 7, None, 9], 100) is None  # a failed run
    assert M.interior_minimum(lams, [10, 9, 10, 10], 100) is None  # one update below the ends of 100: flat
    assert M.interior_minimum(lams, [10, 9, 10, 10], 50) == 2.0  # 2% of 50 samples
    assert M.interior_minimum(lams[:2], [9, 7], 100) is None


def test_every_variant_is_a_plain_run_configuration():
    known = {f.name for f in fields(RunConfig)}
    variants = [*M.cross_variants(), *M._fixed_variants(mujoco=True)]
    assert len({v.label for v in variants}) == len(variants)
    for variant in variants:
        assert set(variant.fields) <= known, variant.label
        RunConfig("rhomboid", "etzd", 50.0, 15.0, duration=0.01, actuator="ideal", **variant.fields)  # valid
    assert len(M.cross_variants()) == len(M.CROSS_MODELS) * (1 + 2 * len(M.SIGMAS)) * len(M.TWISTS)
    assert M.SIGMAS[0] == 1e-9 and M.SIGMAS[-1] == 1e-5 and len(M.SIGMAS) == 9


@pytest.fixture(scope="module")
def mechanism_run(reproduction):
    """The experiment as the shared reproduction ran it (conftest.py, the options :data:`OPTIONS`)."""
    return reproduction.out, reproduction


def test_the_experiment_ranks_every_variant_and_reports_a_verdict(mechanism_run):
    out, rep = mechanism_run
    summary = rep.summaries["paper-mechanism"]
    variants = summary["variants"]
    totals = [math.inf if v["distance"]["total"] is None else v["distance"]["total"] for v in variants]
    assert totals == sorted(totals)
    assert summary["grid"]["variants"] == len(variants) and summary["grid"]["lambda"]["rhomboid"][-1] == 2000.0
    literal = next(v for v in variants if v["label"] == M.LITERAL)
    # the literal variant is the run a user would make, not a special case of the experiment
    direct = RunConfig("rhomboid", "ETZD", 50.0, 15.0, plant="pose", jacobian="paper", actuator="ideal", duration=0.2)
    assert literal["counts"]["rhomboid"] == direct.run().update_count
    new = [v for v in variants if v["trigger_input"] == "new"]
    assert new and all(v["counts"]["rhomboid"] in (None, 1) for v in new)
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "paper-mechanism" in report and ("Within 2% of both counts" in report or "No variant reproduces" in report)
    assert (out / "paper-mechanism.png").stat().st_size > 10_000
    rows = (out / "paper-mechanism.csv").read_text(encoding="utf-8").splitlines()
    assert len(rows) == len(variants) + 1 and rows[0].startswith("rank,label,")
    assert json.loads((out / "paper-mechanism.json").read_text(encoding="utf-8"))["name"] == "paper-mechanism"


def test_the_experiment_is_deterministic_and_resumable(mechanism_run, tmp_path):
    out, _ = mechanism_run
    again = paper.reproduce(tmp_path, only=["paper-mechanism"], workers=1, progress=False, **OPTIONS)
    for name in ("paper-mechanism.csv", "paper-mechanism-sweeps.csv", "paper-mechanism.json"):
        assert (tmp_path / name).read_bytes() == (out / name).read_bytes(), name
    resumed = paper.reproduce(tmp_path, only=["paper-mechanism"], workers=1, progress=False, resume=True, **OPTIONS)
    assert again.simulated > 0 and resumed.simulated == 0
    assert (tmp_path / "paper-mechanism.csv").read_bytes() == (out / "paper-mechanism.csv").read_bytes()


def test_the_slow_compiling_kinds_it_declares_are_those_its_first_batch_brings(tmp_path):
    """A reproduction compiles them ahead (``kinds``); a kind missing there would compile twice."""
    from etzd.batch import Runner
    from etzd.batch.warmup import compiles_apart, kernel_kind
    from etzd.paper.context import make_context
    from etzd.paper.mechanism import run as mechanism_run
    from etzd.paper.registry import get

    ctx = make_context(tmp_path, Runner(None, workers=1, progress=False), dict(OPTIONS))
    first = [M.cross_variants(), M._fixed_variants(mujoco=mechanism_run._mujoco_available())]
    brought = {
        kernel_kind(s.resolved())
        for group in first
        for v in group
        for s in mechanism_run._specs(ctx, v)
        if compiles_apart(s.resolved())
    }
    declared = {kernel_kind(s.resolved()) for s in get("paper-mechanism").kinds(ctx)}
    assert brought and brought <= declared
