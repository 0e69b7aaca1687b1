"""Monte Carlo statistics against values worked out by hand (the mutation target of batch/montecarlo.py).

The Student t quantiles are the table's: t_(0.975, 3) = 3.182446, t_(0.95, 3) = 2.353363,
t_(0.975, 1) = 12.706205.
"""

from __future__ import annotations

import math
import warnings

import pytest

from etzd import RunConfig, Sensor
from etzd.batch import montecarlo
from etzd.batch.montecarlo import POINT_COLUMNS, SUMMARY_COLUMNS, mean_interval, seeded_configs, summarize
from etzd.batch.table import METRIC_COLUMNS
from etzd.config import CONFIG_COLUMNS
from etzd.errors import EtzdError

STD_1234 = math.sqrt(5.0 / 3.0)  # sample standard deviation of 1, 2, 3, 4 (ddof 1)


def _nan(values) -> bool:
    return all(math.isnan(v) for v in values)


def test_interval_of_four_values():
    mean, std, low, high = mean_interval([4.0, 1.0, 3.0, 2.0])
    half = 3.182446 * STD_1234 / 2.0
    assert (mean, std) == (2.5, pytest.approx(STD_1234, rel=1e-12))
    assert (low, high) == (pytest.approx(2.5 - half, rel=1e-6), pytest.approx(2.5 + half, rel=1e-6))


def test_a_lower_confidence_gives_a_narrower_interval():
    _, _, low, high = mean_interval([1.0, 2.0, 3.0, 4.0], confidence=0.9)
    half = 2.353363 * STD_1234 / 2.0
    assert (low, high) == (pytest.approx(2.5 - half, rel=1e-6), pytest.approx(2.5 + half, rel=1e-6))


def test_interval_of_two_values():
    mean, std, low, high = mean_interval([1.0, 3.0])
    assert (mean, std) == (2.0, pytest.approx(math.sqrt(2.0)))
    assert (low, high) == (pytest.approx(2.0 - 12.706205, rel=1e-6), pytest.approx(2.0 + 12.706205, rel=1e-6))


def test_one_value_has_a_mean_only_and_none_has_nothing():
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no spread is computed from one value, so numpy has nothing to warn of
        mean, *rest = mean_interval([7.5])
    assert mean == 7.5 and _nan(rest)
    assert _nan(mean_interval([]))


def test_equal_values_have_a_zero_width_interval():
    assert mean_interval([2.0, 2.0, 2.0]) == (2.0, 0.0, 2.0, 2.0)


NOISY = Sensor(position_std=1e-5)


def test_seeded_configs_is_grid_point_major_and_keeps_big_seeds_exact():
    a = RunConfig("rhomboid", "zd", sensor=NOISY)
    # orientation noise alone is noise
    b = RunConfig("ellipse", "etzd", gamma=15.0, sensor=Sensor(orientation_std=1e-5))
    seeds = [3, 2**63 - 2]
    runs = seeded_configs([a, b], seeds)
    assert [(r.task, r.sensor.seed) for r in runs] == [
        ("rhomboid", 3),
        ("rhomboid", 2**63 - 2),
        ("ellipse", 3),
        ("ellipse", 2**63 - 2),
    ]
    assert runs[0].sensor.position_std == 1e-5 and runs[3].sensor.orientation_std == 1e-5


@pytest.mark.parametrize(
    ("sensor", "says"), [(None, "has none"), (Sensor(), "has a noise-free one"), (Sensor(seed=4), "noise-free")]
)
def test_seeded_configs_needs_a_noisy_sensor(sensor, says):
    with pytest.raises(EtzdError, match=f"needs a noisy sensor.*rhomboid.*{says}"):
        seeded_configs([RunConfig("rhomboid", "zd", sensor=NOISY), RunConfig("rhomboid", "zd", sensor=sensor)], [1])


def test_seeded_configs_bounds_the_run_count(monkeypatch):
    monkeypatch.setattr(montecarlo, "MAX_RUNS", 4)
    configs = [RunConfig("rhomboid", "zd", sensor=NOISY)] * 2
    assert len(seeded_configs(configs, [1, 2])) == 4
    with pytest.raises(EtzdError, match="2 grid points x 3 seeds is 6 runs, above the limit of 4"):
        seeded_configs(configs, [1, 2, 3])


def _row(point: str, mape: float | None, error: str | None = None, gap: float | None = 1.0) -> dict:
    row = {c: f"{point}-{c}" for c in POINT_COLUMNS}
    row.update({m: 10.0 for m in METRIC_COLUMNS}, error=error, seed=0)
    row.update(MAPE=mape, min_inter_event_time=gap)
    return row


def test_summarize_per_point_with_failures_and_missing_values():
    rows = [
        _row("a", 1.0),
        _row("a", 2.0, gap=None),
        _row("a", 3.0, gap=3.0),
        _row("b", 4.0),
        _row("b", None, error="boom"),
        _row("b", 6.0, error="boom"),
    ]
    a, b = summarize(rows, [3, 4, 5])
    assert all(a[c] == f"a-{c}" for c in POINT_COLUMNS) and b["task"] == "b-task"
    assert (a["seeds"], a["runs"], a["failed"]) == ("3:6", 3, 0)
    assert (b["runs"], b["failed"]) == (1, 2)
    assert (a["MAPE_mean"], a["MAPE_std"]) == (2.0, 1.0)
    half = 4.302653 / math.sqrt(3.0)  # t_(0.975, 2) std / sqrt(3)
    assert (a["MAPE_ci_low"], a["MAPE_ci_high"]) == (pytest.approx(2.0 - half, rel=1e-6), pytest.approx(2.0 + half))
    # the missing gap is left out: two values, 1 and 3
    assert (a["min_inter_event_time_mean"], a["min_inter_event_time_std"]) == (2.0, pytest.approx(math.sqrt(2.0)))
    # one good run: a mean, and no spread (None, not NaN)
    assert b["MAPE_mean"] == 4.0
    assert b["MAPE_std"] is None and b["MAPE_ci_low"] is None and b["MAPE_ci_high"] is None
    assert b["update_count_mean"] == 10.0


def test_summarize_a_point_whose_runs_all_failed():
    (point,) = summarize([_row("c", 1.0, error="x"), _row("c", 2.0, error="y")], [0, 1])
    assert (point["runs"], point["failed"], point["seeds"]) == (0, 2, "0:2")
    assert all(point[f"MAPE_{s}"] is None for s in ("mean", "std", "ci_low", "ci_high"))


@pytest.mark.parametrize(("seeds", "text"), [([7], "7:8"), ([1, 5], "1 5"), ([2, 1], "2 1"), ([0, 1, 2], "0:3")])
def test_seed_lists_are_written_as_ranges_when_they_are(seeds, text):
    rows = [_row("p", 1.0) for _ in seeds]
    assert summarize(rows, seeds)[0]["seeds"] == text


def test_a_point_is_named_by_every_configuration_column_and_rows_have_the_summary_columns():
    assert set(POINT_COLUMNS) == set(CONFIG_COLUMNS) - {"seed"}
    assert {"task", "controller", "lambda", "position_std"} <= set(POINT_COLUMNS)
    (point,) = summarize([_row("p", 1.0), _row("p", 2.0)], [0, 1])
    assert tuple(point) == SUMMARY_COLUMNS
