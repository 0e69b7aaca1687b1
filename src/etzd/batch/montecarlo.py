"""Monte Carlo over sensor seeds: one run per seed at each grid point, and the statistics of each
metric per grid point (mean, standard deviation, 95% interval of the mean, Student's t)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from ..config import CONFIG_COLUMNS, RunConfig
from ..errors import EtzdError
from .table import METRIC_COLUMNS
from .values import MAX_RUNS

__all__ = ["seeded_configs", "mean_interval", "summarize", "SUMMARY_COLUMNS", "STAT_SUFFIXES", "CONFIDENCE"]

CONFIDENCE = 0.95
STAT_SUFFIXES = ("mean", "std", "ci_low", "ci_high")
POINT_COLUMNS = tuple(c for c in CONFIG_COLUMNS if c != "seed")
SUMMARY_COLUMNS = (
    POINT_COLUMNS + ("seeds", "runs", "failed") + tuple(f"{m}_{s}" for m in METRIC_COLUMNS for s in STAT_SUFFIXES)
)


def seeded_configs(configs: Sequence[RunConfig], seeds: Sequence[int]) -> list[RunConfig]:
    """Each configuration once per seed (grid point major), its sensor's seed replaced.

    Parameters
    ----------
    configs : sequence of RunConfig
        The grid points, each with a noisy sensor.
    seeds : sequence of int
        The sensor seeds.

    Returns
    -------
    list of RunConfig
        ``len(configs) * len(seeds)`` runs.

    Raises
    ------
    EtzdError
        A configuration without a noisy sensor (every seed would give the same run).
    """
    for config in configs:
        sensor = config.sensor
        if sensor is None or not (sensor.position_std > 0 or sensor.orientation_std > 0):
            raise EtzdError(
                f"seeds: Monte Carlo needs a noisy sensor (position or orientation noise > 0); "
                f"{config.task} {config.label} has {'none' if sensor is None else 'a noise-free one'}"
            )
    runs = len(configs) * len(seeds)
    if runs > MAX_RUNS:
        raise EtzdError(
            f"seeds: {len(configs)} grid points x {len(seeds)} seeds is {runs} runs, above the limit of "
            f"{MAX_RUNS} runs per sweep: use fewer values or seeds"
        )
    return [replace(c, sensor=replace(c.sensor, seed=int(s))) for c in configs for s in seeds]


def mean_interval(values: Sequence[float], confidence: float = CONFIDENCE) -> tuple[float, ...]:
    """``(mean, std, low, high)`` of ``values``: sample standard deviation (ddof 1) and the two-sided
    ``confidence`` interval of the mean, ``mean ± t_(n-1) std / sqrt(n)``.

    With one value the standard deviation and the interval are NaN; with none, everything is.

    Parameters
    ----------
    values : sequence of float
        The samples.
    confidence : float
        The interval's confidence level, in (0, 1).

    Returns
    -------
    tuple of 4 floats
        ``(mean, std, low, high)``.
    """
    x = np.asarray(values, dtype=float)
    if x.size == 0:
        return (math.nan,) * 4
    mean = float(np.mean(x))
    if x.size == 1:
        return mean, math.nan, math.nan, math.nan
    std = float(np.std(x, ddof=1))
    from scipy import stats  # imported here: about half a second, which importing the batch package does not need

    half = float(stats.t.ppf(0.5 + confidence / 2.0, x.size - 1)) * std / math.sqrt(x.size)
    return mean, std, mean - half, mean + half


def _cell(value: float) -> float | None:
    return None if math.isnan(value) else value


def summarize(rows: Sequence[dict], seeds: Sequence[int]) -> list[dict]:
    """One row per grid point (:data:`SUMMARY_COLUMNS`) from the runs' rows.

    Parameters
    ----------
    rows : sequence of dict
        The runs' rows (:data:`CSV_COLUMNS`), ``len(seeds)`` consecutive rows per point (the order
        of :func:`seeded_configs`).
    seeds : sequence of int
        The seeds.

    Returns
    -------
    list of dict
        Mean, standard deviation and interval of every metric per point; failed runs are counted,
        not averaged.
    """
    block = len(seeds)
    out = []
    for start in range(0, len(rows), block):
        mine = rows[start : start + block]
        good = [r for r in mine if r["error"] is None]
        point = {c: mine[0][c] for c in POINT_COLUMNS}
        point.update(seeds=_seeds_text(seeds), runs=len(good), failed=len(mine) - len(good))
        for metric in METRIC_COLUMNS:
            values = [r[metric] for r in good if r[metric] is not None]
            stat = mean_interval(values)
            point.update({f"{metric}_{s}": _cell(v) for s, v in zip(STAT_SUFFIXES, stat, strict=True)})
        out.append(point)
    return out


def _seeds_text(seeds: Sequence[int]) -> str:
    seeds = list(seeds)
    if seeds == list(range(seeds[0], seeds[0] + len(seeds))):
        return f"{seeds[0]}:{seeds[0] + len(seeds)}"
    return " ".join(str(s) for s in seeds)
